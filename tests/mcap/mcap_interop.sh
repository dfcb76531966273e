#!/usr/bin/env bash
# CTest mcap.interop: installs @mcap/core, @mcap/support and @foxglove/rosmsg(2-serialization)
# (pinned by package-lock.json) into WORK with npm ci (offline first, from npm's cache), then runs
# mcap_interop.mjs against FOVEA. Fails, never skips, when node or npm is missing.
# usage: mcap_interop.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
for tool in node npm; do
  command -v "$tool" >/dev/null ||
    { echo "mcap.interop: FAIL: $tool is missing (apt-get install -y nodejs npm)" >&2; exit 1; }
done
mkdir -p "$work"
if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" ||
   [[ ! -d $work/node_modules/@mcap/core ]]; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  (cd "$work" && { npm ci --offline --no-audit --no-fund --ignore-scripts 2>/dev/null ||
                   npm ci --no-audit --no-fund --ignore-scripts; })
fi
cp "$here/mcap_interop.mjs" "$work/"
exec node "$work/mcap_interop.mjs" "$fovea" "$work/run"
