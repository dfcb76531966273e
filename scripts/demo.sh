#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs `fovea demo` on the built-in scenes.
# Extra arguments go to `fovea demo` (try --help).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build >/dev/null
exec build/apps/fovea demo "$@"
