#!/usr/bin/env bash
# Sanitizer passes of the test suite:
#   1. AddressSanitizer + UndefinedBehaviorSanitizer: the whole suite (every CTest test,
#      the CLI end-to-end test included), in build-asan/;
#   2. ThreadSanitizer: the runtime's and the protocol's tests, in build-tsan/.
# Both must be clean: any report fails the run (halt_on_error, -fno-sanitize-recover).
#   scripts/sanitize.sh [asan|tsan|all]     (default all)
# Compiler: $CXX if set, else g++. Uses ccache when installed. Build dirs: $FOVEA_ASAN_DIR,
# $FOVEA_TSAN_DIR (default build-asan, build-tsan next to the sources).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
what=${1:-all}
jobs=$(nproc 2>/dev/null || echo 2)
cxx=${CXX:-g++}
source "$root/scripts/ccache.sh"
asan_dir=${FOVEA_ASAN_DIR:-$root/build-asan}
tsan_dir=${FOVEA_TSAN_DIR:-$root/build-tsan}
t0=$SECONDS

configure() {  # dir flags simulator-flags optimisation
  local dir=$1 flags=$2 sim=$3 opt=$4
  # `opt` -g1 without NDEBUG: assertions stay on. The simulator's ray casting (sensor/src/scene.cpp)
  # gets `sim`: fully instrumented it made the suite ~60x slower than Release (docs/reliability.md).
  cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER="$cxx" "${launcher[@]}" -DFOVEA_BUILD_BENCHMARKS=OFF \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$opt -g1" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
    -DCMAKE_SHARED_LINKER_FLAGS="$flags" -DFOVEA_SIMULATOR_COMPILE_OPTIONS="$sim" >/dev/null
}

if [[ $what == all || $what == asan ]]; then
  echo "== sanitize: ASan+UBSan build of the whole suite ($cxx) in $asan_dir"
  # -O1 (ASan asks for -O1 or more): GCC compiles this tree about 30% faster than at -O2
  # (runtime's node.cpp 30 s against 42 s), and at -O2 the build was 17 of the pass's 21
  # minutes (a fresh-clone run here, 742b853). The simulator keeps -O2: the runtime tests need
  # it to scan in pace.
  configure "$asan_dir" "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    "-fno-sanitize-address-use-after-scope;-fno-sanitize=undefined;-O2" -O1
  cmake --build "$asan_dir" -j "$jobs"
  # detect_leaks: LeakSanitizer needs ptrace-like access; it works in Debian containers
  # by default. A leak fails the run like any other report.
  # detect_stack_use_after_return is left off: it cost another 1.5x (docs/reliability.md).
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:check_initialization_order=1"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  ctest --test-dir "$asan_dir" --output-on-failure -j "$jobs"
  unset ASAN_OPTIONS UBSAN_OPTIONS
  echo "== sanitize: ASan+UBSan clean ($((SECONDS - t0)) s so far)"
fi

if [[ $what == all || $what == tsan ]]; then
  echo "== sanitize: TSan build of the runtime and protocol tests ($cxx) in $tsan_dir"
  # -Wno-tsan: Asio's atomic_thread_fence, which TSan does not model (tests/runtime/tsan.supp).
  # -O2 here: the runtime tests' threads must keep pace with the simulator (harness.hpp).
  configure "$tsan_dir" "-fsanitize=thread -fno-omit-frame-pointer -Wno-tsan" "-fno-sanitize=thread" -O2
  cmake --build "$tsan_dir" -j "$jobs" --target test_runtime test_protocol
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/runtime/tsan.supp"
  # Each binary runs on its own (TSan slows threads ~5-15x; the runtime tests' waits are
  # bounded by conditions, not wall-clock luck).
  "$tsan_dir/tests/test_protocol" --gtest_brief=1
  "$tsan_dir/tests/test_runtime" --gtest_brief=1
  unset TSAN_OPTIONS
  echo "== sanitize: TSan clean"
fi
echo "== sanitize: all clean in $((SECONDS - t0)) s"
