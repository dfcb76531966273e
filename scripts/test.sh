#!/usr/bin/env bash
# The whole test suite, what CI runs:
#   1. installs what is missing (Debian packages; the browser test's npm package) and builds the
#      Release tree from scratch if needed (scripts/setup.sh);
#   2. CTest on it: unit, CLI, child-process and browser tests;
#   3. a bounded libFuzzer pass over the wire decoder, the range-sequence reader, plan
#      validation, the sweep, MCAP, PointCloud2 and Foxglove parsers, after replaying every kept
#      crash input (FOVEA_FUZZ_SECONDS per target, 30);
#   4. the sanitizer passes (scripts/sanitize.sh): ASan + UBSan over the whole suite, TSan over
#      the runtime and protocol tests (FOVEA_SANITIZE=0 skips them, for a quick local run).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
FOVEA_TEST_TOOLS=1 scripts/setup.sh build
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
echo "fovea tests: CTest passed ($((SECONDS - t0)) s so far)"
scripts/fuzz.sh "${FOVEA_FUZZ_SECONDS:-30}"
echo "fovea tests: fuzzers clean ($((SECONDS - t0)) s so far)"
if [[ ${FOVEA_SANITIZE:-1} != 0 ]]; then
  scripts/sanitize.sh all
fi
echo "fovea tests: all passed in $((SECONDS - t0)) s"
