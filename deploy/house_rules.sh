#!/usr/bin/env bash
# The house rules a machine can check (STYLE.md), run by deploy/test.sh before it builds:
#   - every tracked C++ file as clang-format 14 formats it (.clang-format; deploy/format.sh);
#   - no code, script or config comment that points at an issue number: comments say what the
#     code does and why, in words that stay true when the tracker is gone;
#   - commit subjects of at most 72 characters, from the commit these checks start at on
#     (the history before it is kept as it landed).
# Exit 1 naming each breach.
set -euo pipefail
cd "$(dirname "$0")/.."
since=431b813
status=0

bash deploy/format.sh check || status=1

if refs=$(git grep -nE '\b[Ii]ssues? #?[0-9]+\b|\(#[0-9]+\)' -- '*.cc' '*.h' '*.sh' '*.cmake' \
    'CMakeLists.txt' '*.yaml' '*.xml' '*.idl' '*.py' ':!deploy/house_rules.sh'); then
  echo "house rules: comments that point at an issue number instead of saying why:" >&2
  echo "$refs" | sed 's/^/  /' >&2
  status=1
fi

if git cat-file -e "$since^{commit}" 2>/dev/null; then
  long=$(git log --format='%h %s' "$since..HEAD" | awk 'length($0) - index($0, " ") > 72')
  if [[ -n $long ]]; then
    echo "house rules: commit subjects over 72 characters:" >&2
    echo "$long" | sed 's/^/  /' >&2
    status=1
  fi
else
  echo "house rules: commit $since is not in this clone's history; subjects not checked"
fi
[[ $status -eq 0 ]] && echo "house rules: kept"
exit $status
