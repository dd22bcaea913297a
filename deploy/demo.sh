#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run what deformd does end to end
# today. First the planner, offline: the paper's Fig. 6 problem (a steel plate that must bend to pass
# a U-shaped hole), library built or reused, roadmap planned in the rasterised OctoMap, the path
# checked by the independent validator and written to build/demo/. Then the service: deformd serves
# deploy/config/deformd.yaml on private DDS domain 20 over UDP on 127.0.0.1, `deformctl status`
# reads its heartbeat, `deformctl plan` asks for a plan (answered INTERNAL, "planning is not
# available", until the planner is connected to the service), and deformd is stopped with SIGINT
# and must exit 0.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/build.sh deformd deformctl

mkdir -p build/demo
# Libraries are cached in the build tree, so a second run reuses the first run's.
export DEFORMD_CACHE_DIR="$PWD/build/demo/cache"
scenario=deploy/scenarios/plate-u-hole.yaml
echo "== deformctl plan-offline --scenario $scenario --seed 1 --validate"
./build/service/deformctl plan-offline --scenario "$scenario" --seed 1 --validate \
  --out build/demo/plate-u-hole-path.json

real_map=../shared/data/octomap/geb079.bt
if [[ -f "$real_map" ]]; then
  echo "== deformctl map-info $real_map (a real building scan)"
  ./build/service/deformctl map-info "$real_map"
fi

config=deploy/config/deformd.yaml
domain=20  # dds.domain_id in $config; kDemo in tests/integration/domain_ids.h: no test uses it
profile=deploy/fastdds/udp_loopback.xml  # dds.profile in $config
# The profile is given explicitly; a different one from the environment would clash.
unset FASTRTPS_DEFAULT_PROFILES_FILE

echo "== deformd serve --config $config"
./build/service/deformd serve --config "$config" &
deformd_pid=$!
# If anything below fails, stop the deformd this script started (by its pid) and nothing else.
trap 'kill -INT "$deformd_pid" 2>/dev/null || true' EXIT

echo "== deformctl status"
./build/service/deformctl status --profile "$profile" --domain "$domain" --timeout 20

echo "== deformctl plan (paper-steel-plate from d = 0.5 m to d = 0.4 m)"
plan_rc=0
plan_out=$(./build/service/deformctl plan --profile "$profile" --domain "$domain" \
  --object paper-steel-plate --start 0.5 --start-pose 0,0,0.5 --goal 0.4 --goal-pose 0.3,0,0.5 \
  --deadline 1 --rate 100 --timeout 20) || plan_rc=$?
echo "$plan_out"
if [[ $plan_rc -ne 0 && "$plan_out" != INTERNAL:\ planning\ is\ not\ available* ]]; then
  echo "demo: deformctl plan failed (exit $plan_rc)" >&2
  exit 1
fi

echo "== stopping deformd (pid $deformd_pid) with SIGINT"
kill -INT "$deformd_pid"
rc=0
wait "$deformd_pid" || rc=$?
trap - EXIT
if [[ $rc -ne 0 ]]; then
  echo "demo: deformd exited with $rc after SIGINT (expected 0)" >&2
  exit 1
fi
echo "== demo done: deformd exited 0"
