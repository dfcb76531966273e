#!/usr/bin/env bash
# CTest mcap.interop: installs @mcap/core, @mcap/support and @foxglove/rosmsg(2-serialization)
# (pinned by package-lock.json) into WORK with npm ci (offline first, from npm's cache), then runs
# mcap_interop.mjs against FOVEA. Fails, never skips, when node or npm is missing.
# usage: mcap_interop.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../support/npm_packages.sh"
npm_packages mcap.interop "$here" "$work" @mcap/core
cp "$here/mcap_interop.mjs" "$work/"
exec node "$work/mcap_interop.mjs" "$fovea" "$work/run"
