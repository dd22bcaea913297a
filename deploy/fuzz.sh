#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, build-fuzz/), writes their seed corpora and
# runs each for a while: `deploy/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]` (default 600 s, all of
# octomap_decoder plan_request library_file roadmap_file). A crash leaves its input in
# build-fuzz/crashes/ and fails the run; new inputs stay in build-fuzz/fuzz-corpus/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(octomap_decoder plan_request library_file roadmap_file)
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER="${DEFORMD_FUZZ_CXX:-clang++-14}" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DDEFORMD_SANITIZE=ON -DDEFORMD_FUZZ=ON \
  -DDEFORMD_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target deformd_fuzz
geb079=data/octomap/geb079.bt
build-fuzz/fuzz/deformd_fuzz_seeds build-fuzz/fuzz-corpus "$geb079"
mkdir -p build-fuzz/crashes
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in "${targets[@]}"; do
  echo "== fuzz $t for $seconds s =="
  build-fuzz/fuzz/"${t}"_fuzz -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix=build-fuzz/crashes/"$t"- \
    build-fuzz/fuzz-corpus/"$t" || status=1
done
exit "$status"
