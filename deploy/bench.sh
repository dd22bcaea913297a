#!/usr/bin/env bash
# The benchmark of docs/benchmarks.md: install what is missing, build scenario_bench (Release) and
# run it with its default settings over every scenario of deploy/scenarios/ (deformd beside the
# paper, the OMPL LazyPRM/PRM baseline, the cost of map changes), boxed to 28 minutes on 2 cores.
# Tables on stdout and in build/bench/results/, progress on stderr. Arguments go to scenario_bench:
# `bash deploy/bench.sh --quick` takes a few minutes; `--help` lists every option.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/build.sh scenario_bench
mkdir -p build/bench/results
exec ./build/bench/scenario_bench --out-md build/bench/results/benchmarks.md \
  --out-json build/bench/results/benchmarks.json --plot build/bench/results/benchmarks.png "$@"
