#!/usr/bin/env bash
# What validating the streamed trajectory costs in a reply: serves one scenario's object in
# deformd (library built on first use into build/bench/validation/), publishes the scenario's map,
# asks N times for its start -> goal plan over DDS (the first on a fresh roadmap, the others warm)
# and prints, per reply, the validation's and the whole reply's CPU time on the worker thread, as
# the SOLVED message gives them, and the validation's share. A benchmark, not a test. DEFORMD_BIN
# (environment, default build/service) names the folder of the deformd and deformctl to run, so
# that two builds can be measured one after the other.
#   bash bench/validation_share.sh deploy/scenarios/plate-u-hole.yaml [N=6] [DOMAIN=145]
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=$(readlink -f "$1")
n=${2:-6}
domain=${3:-145}
name=$(basename "$scenario" .yaml)
bin=${DEFORMD_BIN:-build/service}
out=build/bench/validation
mkdir -p "$out"
export FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/deploy/fastdds/udp_loopback.xml
cat > "$out/$name.yaml" <<EOC
dds: {domain_id: $domain, profile: $PWD/deploy/fastdds/udp_loopback.xml}
objects:
  - {id: obj, scenario: $scenario, library: $PWD/$out/$name.dlib, roadmap: $PWD/$out/$name.roadmap,
     build_missing_library: true}
workspace: {min: [-5, -5, -1], max: [5, 5, 5]}
workers: 1
limits: {max_deadline_s: 60}
EOC
rm -f "$out/$name.roadmap" "$out/$name.roadmap.bt"
"$bin/deformd" serve --config "$out/$name.yaml" > "$out/$name.log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null || true' EXIT
until grep -q "serving on" "$out/$name.log"; do sleep 1; done
"$bin/deformctl" publish-map --domain "$domain" --scenario "$scenario" > /dev/null
read -r start spose goal gpose rate < <(python3 - "$scenario" <<'PY'
import math, sys, yaml
s = yaml.safe_load(open(sys.argv[1]))
def pose(e):
    x, y, z = e['xyz']; r, p, w = e.get('rpy', [0, 0, 0])
    c = [math.cos(a / 2) for a in (r, p, w)]; n = [math.sin(a / 2) for a in (r, p, w)]
    q = [n[0]*c[1]*c[2] - c[0]*n[1]*n[2], c[0]*n[1]*c[2] + n[0]*c[1]*n[2],
         c[0]*c[1]*n[2] - n[0]*n[1]*c[2], c[0]*c[1]*c[2] + n[0]*n[1]*n[2]]
    return ",".join(str(v) for v in [x, y, z] + q)
print(",".join(map(str, s['start']['m'])), pose(s['start']), ",".join(map(str, s['goal']['m'])),
      pose(s['goal']), s.get('limits', {}).get('sample_rate_hz', 50))
PY
)
for i in $(seq 1 "$n"); do
  "$bin/deformctl" plan --domain "$domain" --object obj --start "$start" --start-pose "$spose" \
    --goal "$goal" --goal-pose "$gpose" --deadline 60 --rate "$rate" --timeout 120 --json |
    python3 -c '
import json, re, sys
j = json.load(sys.stdin)
m = re.search(r"validated \((\d+) equilibria, (\d+) collision checks\) in ([0-9.e-]+) s, CPU ([0-9.e-]+) s of the reply.s ([0-9.e-]+) s", j["message"])
if not m:
    print(j["status"], j["message"]); sys.exit()
eq, checks, wall, cpu, reply_cpu = m.groups()
status, ok, t = j["status"], j["validated"], j["plan_time_s"]
print(f"{status} validated={ok} plan_time {t:.4f} s; validation {eq} equilibria, {checks} checks, "
      f"{float(wall):.4f} s wall, CPU {float(cpu):.4f} s of {float(reply_cpu):.4f} s = "
      f"{100 * float(cpu) / float(reply_cpu):.1f} %")'
done
