#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds from scratch if needed, runs CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
FOVEA_TEST_TOOLS=1 scripts/setup.sh build
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
