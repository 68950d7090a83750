#!/usr/bin/env bash
# Builds the libFuzzer driver (clang, ASan + UBSan) and runs every fuzz target for N seconds.
# Fails on any finding: the input that triggered it is kept in build/fuzz/findings/. Turn it into
# a regression test: copy it to tests/fuzz/corpus/<target>/ (test_fuzz_corpus replays it) and
# add a named test for the bug next to the loader's tests.
#
# Line tables (-g1) are all a finding's stack needs, and the parsers gain nothing from -march:
# both keep this build short.
#
# Usage: scripts/fuzz.sh [--target NAME] [--runs N] [seconds per target, default 60]
#   --target NAME  only this target (PAMCTL_FUZZ_LIST=1 build/fuzz/tests/fuzz/pamctl_fuzz lists them)
#   --runs N       stop each target after N executions instead of after the time
# e.g. issue 19's 10^6 fuzzed frames: scripts/fuzz.sh --target board_frames --runs 1000000
set -euo pipefail

only="" runs=""
while [[ $# -gt 0 && "$1" == --* ]]; do
  case "$1" in
    --target) only="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    *) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
seconds="${1:-60}"
limit=(-max_total_time="$seconds") length="${seconds}s"
[[ -n "$runs" ]] && limit=(-runs="$runs") length="$runs runs"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/fuzz"

echo "fuzz: configuring $build (clang++, address,undefined + libFuzzer)"
cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" -DPAMCTL_MARCH= \
  -DPAMCTL_FUZZ=ON -DPAMCTL_SANITIZE=address,undefined,fuzzer-no-link -DPAMCTL_WERROR=OFF \
  -DBUILD_SHARED_LIBS=OFF -DPAMCTL_BUILD_TESTS=ON -DPAMCTL_BUILD_EXAMPLES=OFF \
  -DPAMCTL_BUILD_PYTHON=OFF -DPAMCTL_WITH_FASTDDS=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" --target pamctl_fuzz -j2
fuzzer="$build/tests/fuzz/pamctl_fuzz"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
mkdir -p "$build/findings"
status=0
targets=$(PAMCTL_FUZZ_LIST=1 "$fuzzer")
if [[ -n "$only" ]]; then
  grep -qx "$only" <<<"$targets" || { echo "fuzz.sh: no target '$only'; targets:" $targets >&2; exit 2; }
  targets="$only"
fi
for target in $targets; do
  seeds="$root/tests/fuzz/corpus/$target"
  work="$build/corpus/$target"  # grows across runs; the seeds in the tree stay as they are
  mkdir -p "$work"
  dict=()
  [[ -f "$root/tests/fuzz/$target.dict" ]] && dict=(-dict="$root/tests/fuzz/$target.dict")
  log="$build/$target.log"
  echo "fuzz: $target for $length (log: $log)"
  if PAMCTL_FUZZ_TARGET="$target" "$fuzzer" "${limit[@]}" -max_len=4096 \
      -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "${dict[@]}" \
      -artifact_prefix="$build/findings/$target-" "$work" "$seeds" >"$log" 2>&1; then
    echo "fuzz: $target clean: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') runs," \
      "$(ls "$work" | wc -l) corpus files"
  else
    status=1
    echo "fuzz: $target FOUND A PROBLEM; input(s):" $(ls "$build/findings/$target-"* 2>/dev/null)
    tail -n 60 "$log"
  fi
done
exit "$status"
