#!/usr/bin/env bash
# The soak benchmark of docs/benchmarks.md: build soak_bench (Release) and run it with its defaults
# (deformd serving plate-u-hole for 20 minutes under 5 clients, a map every 2 s, every 10th
# hostile), figures on stdout and as JSON in build/bench/results/soak-<scenario>.json. Arguments go
# to soak_bench, e.g. `bash deploy/soak.sh --scenario deploy/scenarios/geb079-plate.yaml
# --domain 201`; `--help` lists every option. Loopback UDP only (deploy/fastdds/udp_loopback.xml).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh soak_bench
mkdir -p build/bench/results
scenario=plate-u-hole
args=("$@")
for ((i = 0; i < ${#args[@]}; ++i)); do
  [[ ${args[$i]} == --scenario ]] && scenario="$(basename "${args[$((i + 1))]}" .yaml)"
done
exec ./build/bench/soak_bench --json "build/bench/results/soak-${scenario}.json" "$@"
