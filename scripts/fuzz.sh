#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) and runs each for a bounded time.
#   scripts/fuzz.sh [seconds per target (default $FOVEA_FUZZ_SECONDS or 60)] [target...]
# Targets: protocol (wire decoder + StreamDecoder), sequence (range-sequence reader), plan
# (check_plan and the scanner geometry), sweep (the PCD, PLY and KITTI .bin parsers), mcap
# (the MCAP reader and the PointCloud2 decoder on its messages), point_cloud (the PointCloud2
# decoder), foxglove (the Foxglove server's client messages). Each starts from its committed seeds
# (fuzz/corpus/<target>/) plus the crash inputs kept as regression tests
# (tests/<module>/regressions/), into a working corpus in the build folder (the committed seeds
# are never modified). A crash, leak, timeout or out-of-memory fails the run; its input is
# saved as $build/artifacts/<target>-crash-... (turn it into a regression test: docs/reliability.md).
# Build dir: $FOVEA_FUZZ_DIR (default build-fuzz). Compiler: $FOVEA_FUZZ_CXX (default clang++-14,
# else clang++). Uses ccache when installed.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:-${FOVEA_FUZZ_SECONDS:-60}}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(protocol sequence plan sweep mcap point_cloud foxglove)
build=${FOVEA_FUZZ_DIR:-$root/build-fuzz}
cxx=${FOVEA_FUZZ_CXX:-$(command -v clang++-14 || command -v clang++ || true)}
[[ -n $cxx ]] || { echo "fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
source "$root/scripts/ccache.sh"
jobs=$(nproc 2>/dev/null || echo 2)
t0=$SECONDS

flags="-fsanitize=fuzzer-no-link,address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
if [[ ! -f $build/build.ninja ]]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER="$cxx" "${launcher[@]}" -DFOVEA_BUILD_FUZZERS=ON \
    -DFOVEA_BUILD_TESTS=OFF -DFOVEA_BUILD_BENCHMARKS=OFF \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS="$flags" >/dev/null
fi
cmake --build "$build" -j "$jobs" --target "${targets[@]/#/fuzz_}"
echo "== fuzz: built in $((SECONDS - t0)) s"

regressions_of() {  # target -> folder of its regression inputs
  case $1 in
    protocol) echo "$root/tests/protocol/regressions" ;;
    sequence) echo "$root/tests/io/regressions" ;;
    plan) echo "$root/tests/core/regressions" ;;
    sweep) echo "$root/tests/cloud/regressions" ;;
    mcap) echo "$root/tests/mcap/regressions" ;;
    point_cloud) echo "$root/tests/ros/regressions" ;;
  esac
}

scratch=$(mktemp -d "$([[ -d /dev/shm ]] && echo /dev/shm || echo "${TMPDIR:-/tmp}")/fovea-fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
export FOVEA_FUZZ_SCRATCH=$scratch  # fuzz_sequence's folders (libFuzzer's _Exit skips cleanup)
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
mkdir -p "$build/artifacts"
summary=()
for t in "${targets[@]}"; do
  work=$build/corpus/$t
  mkdir -p "$work"
  seeds=("$root/fuzz/corpus/$t")
  reg=$(regressions_of "$t")
  if [[ -d $reg ]]; then
    seeds+=("$reg")
    # Every kept crash input must run clean first (the fixes stay fixed).
    find "$reg" -type f -print0 | xargs -0 -r "$build/fuzz/fuzz_$t" -runs=1 >/dev/null 2>&1 || {
      echo "fuzz.sh: a regression input of $t fails again:" >&2
      find "$reg" -type f -print0 | xargs -0 -r "$build/fuzz/fuzz_$t" -runs=1 2>&1 | tail -30 >&2
      exit 1
    }
  fi
  log=$build/fuzz-$t.log
  echo "== fuzz: $t for $seconds s"
  if ! "$build/fuzz/fuzz_$t" "$work" "${seeds[@]}" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=8192 -print_final_stats=1 \
      -artifact_prefix="$build/artifacts/$t-" >"$log" 2>&1; then
    tail -60 "$log" >&2
    echo "fuzz.sh: $t failed; the input is in $build/artifacts/ (log: $log)" >&2
    exit 1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  summary+=("$t: ${runs:-?} runs, ${rate:-?} execs/s, coverage ${cov:-?} edges, corpus $(ls "$work" | wc -l) inputs")
done
echo "== fuzz: clean in $((SECONDS - t0)) s"
printf '   %s\n' "${summary[@]}"
