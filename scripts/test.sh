#!/usr/bin/env bash
# The whole test suite: installs what is missing (Debian packages; the browser test's npm
# package), builds from scratch if needed, runs CTest (unit, CLI, child-process and browser
# tests), then a bounded libFuzzer pass over the wire decoder, the range-sequence reader and
# plan validation (FOVEA_FUZZ_SECONDS per target, default 20).
# The sanitizer passes (scripts/sanitize.sh) are run separately: docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
FOVEA_TEST_TOOLS=1 scripts/setup.sh build
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
scripts/fuzz.sh "${FOVEA_FUZZ_SECONDS:-20}"
echo "fovea tests: all passed in $((SECONDS - t0)) s"
