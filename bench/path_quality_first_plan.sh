#!/usr/bin/env bash
# The first plan in a fresh roadmap (library in memory) asked for the first valid path against
# the best: for each scenario and seed, `deformctl plan-offline --validate --json --quality Q`;
# medians over the seeds of the planning time and its search stage, collision checks, distinct
# deformations and path length, the bound each result states, and whether every path validated.
#   bash bench/path_quality_first_plan.sh [OUT_DIR]
# SCENARIOS (default "plate-u-hole plate-hinges ship-box pipe-base"), SEEDS (default "1 2 3").
# Uses build/service/deformctl (bash deploy/build.sh deformctl) and its library cache.
set -euo pipefail
cd "$(dirname "$0")/.."
deformctl=build/service/deformctl
[[ -x $deformctl ]] || { echo "$deformctl not built (bash deploy/build.sh deformctl)" >&2; exit 2; }
out=${1:-$(mktemp -d)}
mkdir -p "$out"
scenarios=${SCENARIOS:-"plate-u-hole plate-hinges ship-box pipe-base"}
seeds=${SEEDS:-"1 2 3"}
for s in $scenarios; do
  for q in best first; do
    for seed in $seeds; do
      $deformctl plan-offline --scenario "deploy/scenarios/$s.yaml" --seed "$seed" --quality "$q" \
        --validate --json > "$out/$s.$q.$seed.json" || true
    done
  done
done
python3 - "$out" "$scenarios" "$seeds" <<'PY'
import json, statistics, sys
out, scenarios, seeds = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
print("| scenario | quality | solved | validated | plan median (ms) | search median (ms; searches) | "
      "checks median | distinct deformations median | length median (m) | returned | length bound |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for s in scenarios:
    for q in ("best", "first"):
        runs = [json.load(open(f"{out}/{s}.{q}.{seed}.json")) for seed in seeds]
        ok = [r for r in runs if r["status"] == "solved"]
        valid = sum(1 for r in ok if r.get("validation", {}).get("valid"))
        med = lambda k: statistics.median(r[k] for r in ok) if ok else float("nan")
        search = lambda k: statistics.median(r["stages"]["search"][k] for r in ok) if ok else float("nan")
        returned = "/".join(sorted({r["returned"] for r in ok})) or "-"
        bound = "/".join(sorted({f'{r["length_bound"]:g}' for r in ok})) or "-"
        print(f"| {s} | {q} | {len(ok)}/{len(runs)} | {valid}/{len(ok)} | "
              f"{1e3 * med('planning_seconds'):.1f} | {1e3 * search('seconds'):.1f}; {search('runs'):.0f} | "
              f"{med('collision_checks'):.0f} | "
              f"{med('distinct_deformations'):g} | {med('path_length'):.3f} | {returned} | {bound} |")
PY
