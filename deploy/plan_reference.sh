#!/usr/bin/env bash
# Records, or compares against, what `deformctl plan-offline` plans for every shipped scenario
# that has a start and a goal, for seeds 1-10: status, roadmap nodes and edges, collision checks,
# edges checked, distinct deformations, path length, samples, and the SHA-256 of the path's
# samples as written by --out (JSON, every double to round-trip precision). A change to the
# code that must not change behaviour (a refactor) leaves every line identical.
#   bash deploy/plan_reference.sh record DIR    # before the change (DIR/reference.tsv)
#   bash deploy/plan_reference.sh compare DIR   # after it: exit 1 and the differing lines if any
# docs/plan_reference/ holds a recording (reference.commit names the commit it was made at).
# Uses build/service/deformctl (bash deploy/build.sh deformctl) and its library cache. SEEDS
# (environment, default "1 2 3 4 5 6 7 8 9 10") and SCENARIOS (default deploy/scenarios/*.yaml)
# narrow the run.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { echo "usage: bash deploy/plan_reference.sh record|compare DIR" >&2; exit 2; }
[[ $# -eq 2 ]] || usage
mode=$1
dir=$2
[[ $mode == record || $mode == compare ]] || usage
deformctl=build/service/deformctl
[[ -x $deformctl ]] || { echo "plan_reference: $deformctl not built (bash deploy/build.sh deformctl)" >&2; exit 2; }
seeds=${SEEDS:-"1 2 3 4 5 6 7 8 9 10"}
scenarios=${SCENARIOS:-$(ls deploy/scenarios/*.yaml)}

mkdir -p "$dir"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
table=$work/plans.tsv
printf 'scenario\tseed\tstatus\tnodes\tedges\tcollision_checks\tedges_checked\tdistinct_deformations\tpath_length\tsamples\tpath_sha256\n' > "$table"

field() {  # field FILE KEY: a scalar of deformctl's JSON report, nested keys joined by '.'
  local file=$1 key=$2
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
for k in sys.argv[2].split("."):
    d = d[k]
print(repr(d) if isinstance(d, float) else d)' "$file" "$key"
}

for scenario in $scenarios; do
  name=$(basename "$scenario" .yaml)
  if ! grep -q '^start:' "$scenario" || ! grep -q '^goal:' "$scenario"; then
    echo "plan_reference: $name has no start and goal (serving only): skipped" >&2
    continue
  fi
  for seed in $seeds; do
    report=$work/$name-$seed.json
    path=$work/$name-$seed.path.json
    rc=0
    "$deformctl" plan-offline --scenario "$scenario" --seed "$seed" --json --out "$path" \
      > "$report" 2> "$work/$name-$seed.err" || rc=$?
    if [[ ! -s $report ]]; then
      echo "plan_reference: $name seed $seed: no report (exit $rc):" >&2
      cat "$work/$name-$seed.err" >&2
      exit 1
    fi
    sha=none
    [[ -s $path ]] && sha=$(sha256sum "$path" | cut -d' ' -f1)
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$seed" \
      "$(field "$report" status)" "$(field "$report" roadmap.nodes)" \
      "$(field "$report" roadmap.edges)" "$(field "$report" collision_checks)" \
      "$(field "$report" edges_checked)" "$(field "$report" distinct_deformations)" \
      "$(field "$report" path_length)" "$(field "$report" samples)" "$sha" >> "$table"
    echo "plan_reference: $name seed $seed: $(tail -1 "$table" | cut -f3-5)" >&2
  done
done

if [[ $mode == record ]]; then
  cp "$table" "$dir/reference.tsv"
  git rev-parse HEAD > "$dir/reference.commit" 2>/dev/null || true
  echo "plan_reference: recorded $(($(wc -l < "$table") - 1)) plans in $dir/reference.tsv"
  exit 0
fi
[[ -f $dir/reference.tsv ]] || { echo "plan_reference: no $dir/reference.tsv (record first)" >&2; exit 2; }
cp "$table" "$dir/compared.tsv"
if diff "$dir/reference.tsv" "$table" > "$work/diff"; then
  echo "plan_reference: all $(($(wc -l < "$table") - 1)) plans identical to $dir/reference.tsv"
else
  echo "plan_reference: plans differ from $dir/reference.tsv (< reference, > now):"
  cat "$work/diff"
  exit 1
fi
