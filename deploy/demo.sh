#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run deformd end to end as its
# users run it. deformd serves deploy/config/deformd.yaml as its own process on private DDS domain
# 20 over UDP on 127.0.0.1 (building the plate's library at the first run); deformctl publishes the
# plate-u-hole scene (the paper's Fig. 6: a steel plate that must bend to pass a U-shaped hole) as
# an OctoMap on rt/octomap_binary, asks for a plan, and a controller-side `deformctl watch` receives
# the streamed trajectory; the demo prints a summary (plan time, reply latency, samples received and
# their rate, distinct deformations), renders the path as a PNG, and stops deformd with SIGINT
# (it must exit 0, saving its roadmap for the next start).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/build.sh deformd deformctl

bin=./build/service
out=build/demo
mkdir -p "$out"
config=deploy/config/deformd.yaml
domain=20  # dds.domain_id in $config; kDemo in tests/support/domain_ids.h: no test uses it
profile=deploy/fastdds/udp_loopback.xml  # dds.profile in $config
scenario=deploy/scenarios/plate-u-hole.yaml  # the settings of paper-steel-plate in $config
# The profile is given explicitly; a different one from the environment would clash.
unset FASTRTPS_DEFAULT_PROFILES_FILE
dds=(--profile "$profile" --domain "$domain")

# The value of "key" in a JSON file deformctl wrote (its first occurrence).
field() { sed -n "s/^ *\"$2\": \"\{0,1\}\([^\",]*\)\"\{0,1\},\{0,1\}$/\1/p" "$1" | head -n 1; }

echo "== deformd serve --config $config"
$bin/deformd serve --config "$config" > "$out/deformd.log" 2>&1 &
deformd_pid=$!
# If anything below fails, stop the deformd this script started (by its pid) and nothing else.
trap 'kill -INT "$deformd_pid" 2>/dev/null || true' EXIT

echo "== deformctl status (waits for the heartbeat; the first run builds the library first)"
$bin/deformctl status "${dds[@]}" --timeout 60

echo "== deformctl watch: a controller subscribing to rt/deformd/trajectory"
$bin/deformctl watch "${dds[@]}" --count 1 --timeout 90 --out "$out/trajectory.json" --json \
  > "$out/watch.json" &
watch_pid=$!

echo "== deformctl publish-map --scenario $scenario"
$bin/deformctl publish-map "${dds[@]}" --scenario "$scenario" --timeout 30

echo "== deformctl plan (paper-steel-plate from the first room to the second, d = 0.5 m at both)"
plan_rc=0
$bin/deformctl plan "${dds[@]}" --object paper-steel-plate \
  --start 0.5 --start-pose=-0.25,-0.2,0.1 --goal 0.5 --goal-pose=-0.25,0.2,0.1 \
  --deadline 20 --rate 100 --timeout 60 --json > "$out/plan.json" || plan_rc=$?
cat "$out/plan.json"
if [[ $plan_rc -ne 0 ]]; then
  echo "demo: deformctl plan did not get SOLVED (exit $plan_rc)" >&2
  exit 1
fi

echo "== waiting for the streamed trajectory ($(field "$out/plan.json" trajectory_duration_s) s)"
wait "$watch_pid"

echo "== deformctl render"
$bin/deformctl render --path "$out/trajectory.json" --scenario "$scenario" \
  --out "$out/plate-u-hole.png"

# Peak resident memory of deformd so far (the issue's bound: 512 MB serving this configuration).
peak_rss=$(sed -n 's/^VmHWM:[[:space:]]*//p' "/proc/$deformd_pid/status" 2>/dev/null || true)

echo "== stopping deformd (pid $deformd_pid) with SIGINT"
kill -INT "$deformd_pid"
rc=0
wait "$deformd_pid" || rc=$?
trap - EXIT
cat "$out/deformd.log"
if [[ $rc -ne 0 ]]; then
  echo "demo: deformd exited with $rc after SIGINT (expected 0)" >&2
  exit 1
fi

echo "== summary"
echo "plan:          $(field "$out/plan.json" status), $(field "$out/plan.json" distinct_deformations) distinct deformations, map version $(field "$out/plan.json" map_version)"
echo "plan time:     $(field "$out/plan.json" plan_time_s) s"
echo "reply latency: $(field "$out/plan.json" reply_latency_ms) ms (request sent to reply received)"
echo "stream:        $(field "$out/watch.json" samples) samples received at $(field "$out/watch.json" measured_rate_hz) Hz (asked $(field "$out/watch.json" stream_rate_hz) Hz), final marker $(field "$out/watch.json" final_received)"
echo "deformd peak resident memory (VmHWM): ${peak_rss:-unknown} (bound: 512 MB)"
echo "picture:       $out/plate-u-hole.png"
echo "== demo done: deformd exited 0"
