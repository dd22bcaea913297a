#!/usr/bin/env bash
# Where deformd's first plan on a map it has not seen spends its time, by perf: runs scenario_bench
# on one scenario with only the first plans (--no-changes, --no-ompl, --no-validate) under
# `perf record` with DWARF call graphs, then splits the samples under RoadmapPlanner::Plan by the
# stage they are in (the outermost stage function below Plan: growth, lazy search, edge checks,
# node checks, query ends, path) and by what runs at the leaves (the collision checker, the cell
# index, the placement KD tree, equilibrium solves, allocation). A benchmark, not a test.
#   bash bench/plan_profile.sh plate-u-hole [SEEDS=10] [OUT=build/bench/profile]
# perf must be allowed to sample user space (kernel.perf_event_paranoid <= 2); on a machine
# without hardware counters it falls back to cpu-clock.
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=$1
seeds=${2:-10}
out=${3:-build/bench/profile}
mkdir -p "$out"
command -v perf >/dev/null || { echo "plan_profile: perf not found (apt-get install linux-perf)" >&2; exit 2; }
[[ -x build/bench/scenario_bench ]] || bash deploy/build.sh scenario_bench
perf record -e cycles:u --call-graph dwarf,16384 -F 1000 -o "$out/$scenario.data" -- \
  build/bench/scenario_bench --only "$scenario" --seeds "$seeds" --no-ompl --no-changes \
  --no-validate > "$out/$scenario.md" 2> "$out/$scenario.log"
grep -E "^\| $scenario \| warm \|" "$out/$scenario.md" || true
perf script -i "$out/$scenario.data" -F ip,sym --no-inline 2>/dev/null | python3 -c '
import collections, sys
STAGES = [("query ends", ("RoadmapPlanner::QueryNode", "RoadmapPlanner::EndCheck")),
          ("growth", ("RoadmapPlanner::Grow",)),
          ("edge checks", ("RoadmapPlanner::CheckEdge",)),
          ("node checks", ("RoadmapPlanner::CheckNode",)),
          ("lazy search", ("LifelongSearch::",)),
          ("path + shortcut", ("RoadmapPlanner::BuildPath", "RoadmapPlanner::PathBetween"))]
LEAVES = [("collision checker", ("WorldCollisionChecker::FindCollision",
                                 "WorldCollisionChecker::InCollision")),
          ("equilibrium solves", ("EquilibriumSolver::",)),
          ("shapes (ComputeShape)", ("ComputeShape",)),
          ("cell index", ("AppendCells", "CellCollector", "CellIndex::")),
          ("placement KD tree", ("PlacementIndex::",)),
          ("malloc / free", ("malloc", "_int_free", "cfree", "operator new", "operator delete"))]
def first(frames, table):
    for f in frames:
        for name, keys in table:
            if any(k in f for k in keys):
                return name
    return None
total = under = 0
stage, leaf, own = collections.Counter(), collections.Counter(), collections.Counter()
def flush(chain):
    global total, under
    if not chain:
        return
    total += 1
    idx = [i for i, f in enumerate(chain) if "RoadmapPlanner::Plan" in f]
    if not idx:
        return
    under += 1
    sub = chain[:idx[-1]]  # leaf first, up to (not including) Plan
    s = first(reversed(sub), STAGES) or "other"  # the outermost stage function
    stage[s] += 1
    leaf[first(sub, LEAVES) or "the stage itself"] += 1  # the innermost match
    name = sub[0].replace("(anonymous namespace)", "{anon}").split("(")[0][:80] if sub else "?"
    own[(s, name)] += 1
chain = []
for line in sys.stdin:
    if not line.strip():
        flush(chain); chain = []
    elif line[0] in " \t":
        parts = line.strip().split(" ", 1)
        chain.append(parts[1] if len(parts) > 1 else parts[0])
    else:
        flush(chain); chain = []
flush(chain)
under = max(under, 1)
print(f"{total} samples, {under} under RoadmapPlanner::Plan ({100 * under / max(total, 1):.1f} %)")
print("\n| stage | share of Plan |\n|---|---|")
for s, n in stage.most_common():
    print(f"| {s} | {100 * n / under:.1f} % |")
print("\n| at the leaves | share of Plan |\n|---|---|")
for s, n in leaf.most_common():
    print(f"| {s} | {100 * n / under:.1f} % |")
print("\n| stage / self symbol | share of Plan |\n|---|---|")
for (s, f), n in own.most_common(12):
    print(f"| {s} / `{f}` | {100 * n / under:.1f} % |")
' | tee "$out/$scenario.stages.md"
