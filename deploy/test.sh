#!/usr/bin/env bash
# The README's second command: install what is missing, check the house rules (format, comments,
# commit subjects: deploy/house_rules.sh), build, run every test through ctest
# (output of failing tests shown), then build the unit tests of planner/ and perception/ with
# AddressSanitizer + UndefinedBehaviorSanitizer (-O1 -g1, build-asan/) and run them too, then
# build the libFuzzer targets with clang (build-fuzz/) and run each for DEFORMD_FUZZ_SECONDS
# (default 20 s; 0 skips the stage).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/house_rules.sh
# Only what ctest runs (the deformd_tests target): the benchmarks other than scenario_bench, which
# no test runs, are left to deploy/bench.sh and `deploy/build.sh` without arguments.
bash deploy/build.sh deformd_tests
# DDS tests pick their profile themselves; one from the caller's environment would clash.
unset FASTRTPS_DEFAULT_PROFILES_FILE
ctest --test-dir build --output-on-failure --no-tests=error -j"$(nproc)"

echo "== unit tests under AddressSanitizer + UndefinedBehaviorSanitizer =="
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
# -O1 -g1: what the sanitizers need (line numbers in reports) at half the compile time of -O2 -g.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DDEFORMD_SANITIZE=ON \
  -DDEFORMD_UNIT_ONLY=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -L unit --output-on-failure --no-tests=error -j"$(nproc)"

fuzz_seconds="${DEFORMD_FUZZ_SECONDS:-20}"
if [[ $fuzz_seconds -gt 0 ]]; then
  echo "== fuzz targets under AddressSanitizer + UndefinedBehaviorSanitizer, ${fuzz_seconds} s each =="
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DDEFORMD_SANITIZE=ON -DDEFORMD_FUZZ=ON -DDEFORMD_BUILD_BENCH=OFF \
    -DDEFORMD_FUZZ_SECONDS="$fuzz_seconds" >/dev/null
  cmake --build build-fuzz -j"$(nproc)" --target deformd_fuzz
  ctest --test-dir build-fuzz -L fuzz --output-on-failure --no-tests=error -j"$(nproc)"
fi
