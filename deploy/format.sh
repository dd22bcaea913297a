#!/usr/bin/env bash
# The house format (.clang-format, Google style at 100 columns) over every tracked C++ file.
#   bash deploy/format.sh check   # exit 1 naming each file clang-format would change (CI runs this)
#   bash deploy/format.sh fix     # rewrite those files in place
# Uses Debian 12's clang-format (14), which deploy/bootstrap.sh installs; another version may
# format some constructs differently, so the check insists on 14.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { echo "usage: bash deploy/format.sh check|fix" >&2; exit 2; }
[[ $# -eq 1 ]] || usage
tool=clang-format-14
command -v "$tool" >/dev/null || { echo "format: $tool not found (bash deploy/bootstrap.sh installs it)" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cc' '*.h')
case $1 in
  check)
    # One run over every file; each file it would change is named in its "file:line:col: error:"
    # lines.
    rc=0
    report=$("$tool" --style=file --dry-run -Werror "${files[@]}" 2>&1 >/dev/null) || rc=$?
    mapfile -t bad < <(sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error:.*/\1/p' <<< "$report" | sort -u)
    if [[ $rc -ne 0 && ${#bad[@]} -eq 0 ]]; then
      echo "format: $tool failed: $report" >&2
      exit 2
    fi
    if [[ ${#bad[@]} -gt 0 ]]; then
      echo "format: ${#bad[@]} of ${#files[@]} C++ files differ from .clang-format (bash deploy/format.sh fix):" >&2
      printf '  %s\n' "${bad[@]}" >&2
      exit 1
    fi
    echo "format: all ${#files[@]} C++ files follow .clang-format"
    ;;
  fix) "$tool" --style=file -i "${files[@]}" ;;
  *) usage ;;
esac
