#!/usr/bin/env bash
# The first plan on a map deformd has never seen, with and without a workspace roadmap: for each
# scenario, `deformctl precompute --scenario` grows its workspace roadmap (size, build time), then
# `deformctl plan-offline --validate` plans once in a fresh roadmap and once in the workspace
# roadmap with the scenario's map applied to it as a change from the empty map. One run each.
#   bash bench/workspace_roadmap_first_plan.sh [OUT_DIR]     # SCENARIOS="plate-u-hole ship-box"
# Uses build/service/deformctl (bash deploy/build.sh deformctl) and its library cache.
# EXTRA_PRECOMPUTE (environment) adds options to precompute, e.g. "--nodes 4000 --max-memory-mb 512".
set -euo pipefail
cd "$(dirname "$0")/.."
deformctl=build/service/deformctl
[[ -x $deformctl ]] || { echo "$deformctl not built (bash deploy/build.sh deformctl)" >&2; exit 2; }
out=${1:-$(mktemp -d)}
mkdir -p "$out"
scenarios=${SCENARIOS:-"plate-u-hole ship-box"}
printf 'scenario\twr_nodes\twr_edges\twr_MiB\twr_build_s\tload_s\tapply_s\treopened_%%\tfresh_plan_s\tfresh_checks\tfresh_rounds\twr_plan_s\twr_checks\twr_rounds\tvalid\n'
for s in $scenarios; do
  file=deploy/scenarios/$s.yaml
  wr=$out/$s.workspace.roadmap
  # shellcheck disable=SC2086
  $deformctl precompute --scenario "$file" --out "$wr" --json ${EXTRA_PRECOMPUTE:-} \
    > "$out/$s.precompute.json" 2> "$out/$s.precompute.err"
  $deformctl plan-offline --scenario "$file" --validate --json > "$out/$s.fresh.json"
  $deformctl plan-offline --scenario "$file" --validate --json --workspace-roadmap "$wr" \
    > "$out/$s.workspace.json"
  python3 - "$s" "$out/$s.precompute.json" "$out/$s.fresh.json" "$out/$s.workspace.json" <<'PY'
import json, sys
name, pre, fresh, ws = sys.argv[1], *(json.load(open(p)) for p in sys.argv[2:])
w = ws["workspace_roadmap"]
reopened = 100.0 * (w["nodes_reopened"] + w["edges_reopened"]) / max(1, pre["nodes"] + pre["edges"])
valid = fresh.get("validation", {}).get("valid") and ws.get("validation", {}).get("valid")
print("\t".join(str(x) for x in [
    name, pre["nodes"], pre["edges"], f'{pre["file_bytes"] / 2**20:.1f}', f'{pre["build_seconds"]:.2f}',
    f'{w["load_seconds"]:.3f}', f'{w["apply_seconds"]:.3f}', f'{reopened:.0f}',
    f'{fresh["planning_seconds"]:.3f}', fresh["collision_checks"], fresh["growth_rounds"],
    f'{ws["planning_seconds"]:.3f}', ws["collision_checks"], ws["growth_rounds"],
    "yes" if valid else "NO"]))
PY
done
