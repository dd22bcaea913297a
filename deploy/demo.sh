#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the smallest end-to-end run
# of the service that exists today: deformd serves on a private DDS domain over UDP on 127.0.0.1,
# `deformctl status` reads its heartbeat, and deformd is stopped with SIGINT and must exit 0.
# (Later issues make this the planner demo: map, plan request, streamed trajectory, picture.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/build.sh deformd deformctl

domain=20  # kDemo in tests/integration/domain_ids.h: no test uses it
profile=deploy/fastdds/udp_loopback.xml
# The profile is given on the command line; a different one from the environment would clash.
unset FASTRTPS_DEFAULT_PROFILES_FILE

echo "== deformd serve on DDS domain $domain ($profile)"
./build/service/deformd serve --profile "$profile" --domain "$domain" --status-period 0.5 &
deformd_pid=$!
# If anything below fails, stop the deformd this script started (by its pid) and nothing else.
trap 'kill -INT "$deformd_pid" 2>/dev/null || true' EXIT

echo "== deformctl status"
./build/service/deformctl status --profile "$profile" --domain "$domain" --timeout 20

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
