#!/usr/bin/env bash
# Configures and builds deformd in ./build (Release, Ninja, ccache when present). Used by demo.sh
# and test.sh. With arguments, builds only those targets (e.g. `deploy/build.sh deformd deformctl`).
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
if [[ $# -gt 0 ]]; then
  cmake --build build -j"$(nproc)" --target "$@"
else
  cmake --build build -j"$(nproc)"
fi
