#!/usr/bin/env bash
# Configures and builds deformd in ./build (Release, Ninja, ccache when present). Used by demo.sh
# and test.sh. With arguments, builds only those targets (e.g. `deploy/build.sh deformd deformctl`).
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
# DEFORMD_TEST_DOMAIN_OFFSET (environment, default 0) shifts the DDS domains of the tests: set it
# when another checkout runs its tests on this machine at the same time.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DDEFORMD_TEST_DOMAIN_OFFSET="${DEFORMD_TEST_DOMAIN_OFFSET:-0}" >/dev/null
if [[ $# -gt 0 ]]; then
  cmake --build build -j"$(nproc)" --target "$@"
else
  cmake --build build -j"$(nproc)"
fi
