#!/usr/bin/env bash
# How the workspace roadmap grows with the workspace's volume: plate-u-hole's cell scaled to 1, 2, 4
# and 8 times its volume (bench/workspace_volume_scenario.py says exactly what is scaled: workspace
# and placement boxes by the cube root, the same obstacles, the new space known free). For each
# factor and seed:
#   bounded  `deformctl precompute --scenario` as shipped: up to max_new_nodes (20000) nodes within
#            the object's memory bound (serve's default max_memory_mb 128, of which the roadmap
#            keeps 112 MiB): says at which factor, and how far short, the bound stops the growth;
#   density  the same node density at every factor, NODES_PER_CELL nodes per 1x cell (default 1200,
#            what the bound holds at 1x), the bound raised to RAISED_MB_PER_CELL MiB per 1x cell
#            (default 256) so that it does not stop the growth: the curve's four points;
# then the first plan on the never-seen map (`deformctl plan-offline --validate`): in a fresh
# roadmap, in the density roadmap and in the bounded roadmap, each map applied as a change from the
# empty map; each with the scenario's budget scaled with the volume (the curve) and as shipped
# (whether it still suffices), and each within PLAN_DEADLINE_S seconds (default 60): a plan still
# searching then is reported as stopped at the deadline, a lower bound on its time. Build time and file size from precompute's report; peak memory (largest resident set)
# from /usr/bin/time. Writes OUT_DIR/runs.tsv (one line per factor and seed), OUT_DIR/summary.tsv
# and OUT_DIR/summary.md (medians over seeds) and, when build/bench/workspace_volume_plot is
# built, OUT_DIR/workspace_volume.png.
#   bash bench/workspace_volume.sh [OUT_DIR]      # FACTORS="1 2 4 8" SEEDS="1 2 3"
#   SUMMARY_ONLY=1 bash bench/workspace_volume.sh OUT_DIR   # the tables and plot again, no runs
# Uses build/service/deformctl (bash deploy/build.sh deformctl workspace_volume_plot).
set -euo pipefail
cd "$(dirname "$0")/.."
deformctl=build/service/deformctl
plot=build/bench/workspace_volume_plot
[[ -x $deformctl ]] || { echo "$deformctl not built (bash deploy/build.sh deformctl)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "/usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
out=${1:-$(mktemp -d)}
mkdir -p "$out"
scenario=${SCENARIO:-deploy/scenarios/plate-u-hole.yaml}
factors=${FACTORS:-"1 2 4 8"}
seeds=${SEEDS:-"1 2 3"}
per_cell=${NODES_PER_CELL:-1200}
raised=${RAISED_MB_PER_CELL:-256}
deadline_ms=$(python3 -c "print(round(1000 * ${PLAN_DEADLINE_S:-60}))")
[[ -n ${SUMMARY_ONLY:-} ]] || {
  echo "started $(date -u '+%F %T') UTC on $(nproc) cores; load average $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "factors $factors; seeds $seeds; $per_cell nodes per cell; raised bound $raised MiB per cell;" \
    "plan deadline $deadline_ms ms"
} > "$out/machine.txt"

# Runs "$@" under /usr/bin/time, its stdout to $1.json, its stderr to $1.err, its exit code to
# $1.rc and the peak resident set (KiB) to $1.rss. A failure is recorded, not fatal: plan-offline
# exits 2 when the query's budget ran out with no path (its JSON says which bound), 3 when the path
# failed validation.
timed() {
  local stem=$1 rc=0
  shift
  /usr/bin/time -f '%M' -o "$stem.rss" "$@" > "$stem.json" 2> "$stem.err" || rc=$?
  echo "$rc" > "$stem.rc"
  if [[ $rc != 0 ]]; then echo "exit $rc: $* (see $stem.json, $stem.err)" >&2; fi
}

for seed in $seeds; do
  [[ -z ${SUMMARY_ONLY:-} ]] || break
  for f in $factors; do
    stem=$out/x$f-s$seed
    for budget in shipped scaled; do
      python3 bench/workspace_volume_scenario.py "$scenario" "$f" "$seed" $budget "$stem.$budget.yaml"
    done
    echo "factor $f, seed $seed: precompute (bounded, density), plan (fresh, density, bounded)" >&2
    timed "$stem.bounded" "$deformctl" precompute --scenario "$stem.shipped.yaml" \
      --out "$stem.bounded.roadmap" --json
    nodes=$(python3 -c "print(round($per_cell * $f))")
    mb=$(python3 -c "print(round($raised * $f))")
    timed "$stem.density" "$deformctl" precompute --scenario "$stem.scaled.yaml" \
      --out "$stem.density.roadmap" --json --nodes "$nodes" --max-memory-mb "$mb"
    for kind in fresh density bounded; do
      roadmap=()
      if [[ $kind != fresh ]]; then
        [[ -f $stem.$kind.roadmap ]] || continue
        roadmap=(--workspace-roadmap "$stem.$kind.roadmap")
      fi
      timed "$stem.$kind-shipped" "$deformctl" plan-offline --scenario "$stem.shipped.yaml" \
        --validate --json --deadline-ms "$deadline_ms" "${roadmap[@]}"
      # A query's work does not depend on its budget until the budget stops it: a plan solved
      # within the shipped budget is the scaled budget's plan too, so it runs again only when not.
      if [[ $(cat "$stem.$kind-shipped.rc") == 2 ]]; then
        timed "$stem.$kind-scaled" "$deformctl" plan-offline --scenario "$stem.scaled.yaml" \
          --validate --json --deadline-ms "$deadline_ms" "${roadmap[@]}"
      else
        for x in json err rc rss; do cp "$stem.$kind-shipped.$x" "$stem.$kind-scaled.$x"; done
      fi
    done
    [[ -n ${KEEP_ROADMAPS:-} ]] || rm -f "$stem.bounded.roadmap" "$stem.density.roadmap"
  done
done
[[ -n ${SUMMARY_ONLY:-} ]] ||
  echo "finished $(date -u '+%F %T') UTC; load average $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"

python3 - "$out" "$per_cell" "$raised" "$factors" "$seeds" <<'PY'
import json, os, statistics, sys
out, per_cell, raised = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
factors, seeds = sys.argv[4].split(), sys.argv[5].split()

def load(stem):
    try:
        with open(stem + ".json") as f:
            j = json.load(f)
    except (OSError, ValueError):
        return None
    try:
        with open(stem + ".rss") as f:
            j["peak_rss_mib"] = int(f.read().split()[-1]) / 1024
    except (OSError, ValueError, IndexError):
        j["peak_rss_mib"] = float("nan")
    return j

def pre(j, target, limit_mib):
    if j is None:
        return {"nodes": "-", "edges": "-", "file_mib": "-", "build_s": "-", "rss_mib": "-",
                "mem_mib": "-", "evicted": "-", "bound_hit": "failed", "target": target}
    roadmap_limit = limit_mib - min(16, limit_mib / 8)  # what serve leaves the roadmap
    hit = j["nodes_evicted"] > 0 or (j["nodes"] < target and
                                     j["memory_bytes"] >= 0.95 * roadmap_limit * 2**20)
    return {"nodes": j["nodes"], "edges": j["edges"], "file_mib": j["file_bytes"] / 2**20,
            "build_s": j["build_seconds"], "rss_mib": j["peak_rss_mib"],
            "mem_mib": j["memory_bytes"] / 2**20, "evicted": j["nodes_evicted"],
            "bound_hit": "yes" if hit else "no", "target": target}

def plan(j, p):
    if j is None:
        return {"plan_s": "-", "stopped_s": "-", "checks": "-", "rounds": "-", "nodes": "-",
                "status": "failed",
                "valid": "-", "solved": 0, "reopened_pct": "-", "apply_s": "-", "load_s": "-",
                "dd": "-", "message": "no report (see its .err)", "stop": "failed"}
    solved = j["status"] == "solved"
    v = j.get("validation", {}).get("valid")
    # The time of a query whose budget ran out is where it stopped, not a plan's: kept apart.
    r = {"plan_s": j["planning_seconds"] if solved else "-",
         "stopped_s": "-" if solved else j["planning_seconds"],
         "checks": j["collision_checks"], "rounds": j["growth_rounds"],
         "nodes": j["roadmap"]["nodes"], "status": j["status"],
         "valid": ("yes" if v else "NO") if solved else "no path", "solved": int(solved),
         "dd": j["distinct_deformations"] if solved else "-",
         "reopened_pct": "-", "apply_s": "-", "load_s": "-",
         "message": j["message"].replace("\t", " ").replace("\n", " "),
         "stop": "-" if solved else ("deadline" if "deadline" in j["message"] else "budget")}
    w = j.get("workspace_roadmap")
    if w and p and p["nodes"] != "-":
        r["reopened_pct"] = 100.0 * (w["nodes_reopened"] + w["edges_reopened"]) / max(
            1, p["nodes"] + p["edges"])
        r["apply_s"], r["load_s"] = w["apply_seconds"], w["load_seconds"]
    return r

rows = []
for seed in seeds:
    for f in factors:
        stem = os.path.join(out, f"x{f}-s{seed}")
        fx = float(f)
        b = pre(load(stem + ".bounded"), 20000, 128)
        d = pre(load(stem + ".density"), round(per_cell * fx), round(raised * fx))
        row = {"factor": fx, "seed": int(seed)}
        row.update({"bounded_" + k: v for k, v in b.items()})
        row.update({"density_" + k: v for k, v in d.items()})
        for budget in ("scaled", "shipped"):
            for kind, p in (("fresh", None), ("density", d), ("bounded", b)):
                row.update({f"{kind}_{budget}_{k}": v
                            for k, v in plan(load(f"{stem}.{kind}-{budget}"), p).items()})
        rows.append(row)

def fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else str(v)

cols = list(dict.fromkeys(c for r in rows for c in r))
with open(os.path.join(out, "runs.tsv"), "w") as f:
    f.write("\t".join(cols) + "\n")
    for r in rows:
        f.write("\t".join(fmt(r[c]) for c in cols) + "\n")

def med(fx, col):
    v = [r[col] for r in rows if r["factor"] == fx and isinstance(r[col], (int, float))]
    return statistics.median(v) if v else float("nan")

def all_of(fx, col):
    return ",".join(sorted({str(r[col]) for r in rows if r["factor"] == fx}))

numeric = [c for c in cols if c not in ("factor", "seed") and not c.endswith("message") and
           any(isinstance(r[c], (int, float)) for r in rows)]
text = [c for c in cols if c not in ("factor", "seed") and c not in numeric]
with open(os.path.join(out, "summary.tsv"), "w") as f:
    f.write("\t".join(["factor", "seeds"] + numeric + text) + "\n")
    for fx in sorted({r["factor"] for r in rows}):
        n = sum(1 for r in rows if r["factor"] == fx)
        f.write("\t".join([fmt(fx), str(n)] + [
            fmt(sum(r[c] for r in rows if r["factor"] == fx) if c.endswith("_solved")
                else med(fx, c)) for c in numeric] +
                          [all_of(fx, c) for c in text]) + "\n")

def m(fx, col, spec):
    v = med(fx, col)
    return "-" if v != v else format(v, spec)

def solved(fx, kind):
    n = sum(r[kind + "_solved"] for r in rows if r["factor"] == fx)
    return f"{n}/{sum(1 for r in rows if r['factor'] == fx)}"

def first_plan(fx, kind):
    n = sum(r[kind + "_solved"] for r in rows if r["factor"] == fx)
    runs = sum(1 for r in rows if r["factor"] == fx)
    if n == 0:
        return f"none solved, stopped after {m(fx, kind + '_stopped_s', '.0f')} s ({all_of(fx, kind + '_stop')})"
    text = f"{m(fx, kind + '_plan_s', '.2f')} s ({m(fx, kind + '_checks', '.0f')})"
    return text if n == runs else f"{text}, solved {n}/{runs}"

lines = [
    "| volume | bounded at 128 MiB: nodes (of 20000), bound hit | density: nodes / edges | file | "
    "build | peak memory | re-opened | first plan, fresh (checks) | first plan, density roadmap "
    "(checks) | first plan, bounded roadmap (checks) | valid | shipped budget: solved fresh / "
    "density / bounded |",
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
for fx in sorted({r["factor"] for r in rows}):
    valid = " / ".join(all_of(fx, k + "_scaled_valid") for k in ("fresh", "density", "bounded"))
    shipped = " / ".join(solved(fx, k + "_shipped") for k in ("fresh", "density", "bounded"))
    lines.append(
        f"| {fx:g}x | {m(fx, 'bounded_nodes', '.0f')}, {all_of(fx, 'bounded_bound_hit')} | "
        f"{m(fx, 'density_nodes', '.0f')} / {m(fx, 'density_edges', '.0f')} | "
        f"{m(fx, 'density_file_mib', '.1f')} MiB | {m(fx, 'density_build_s', '.1f')} s | "
        f"{m(fx, 'density_rss_mib', '.0f')} MiB | "
        f"{m(fx, 'density_scaled_reopened_pct', '.0f')} % | "
        f"{first_plan(fx, 'fresh_scaled')} | {first_plan(fx, 'density_scaled')} | "
        f"{first_plan(fx, 'bounded_scaled')} | {valid} | {shipped} |")
with open(os.path.join(out, "summary.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
if [[ -x $plot ]]; then
  "$plot" --summary "$out/summary.tsv" --out "$out/workspace_volume.png"
  echo "plot: $out/workspace_volume.png" >&2
fi
echo "results in $out" >&2
