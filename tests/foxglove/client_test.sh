#!/usr/bin/env bash
# CTest foxglove.client: installs Foxglove's client packages (pinned by package-lock.json) into
# WORK with npm ci (offline first, from npm's cache), then runs client_test.mjs against FOVEA.
# Fails, never skips, when node or npm is missing (scripts/setup.sh installs them).
# usage: client_test.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
for tool in node npm; do
  command -v "$tool" >/dev/null ||
    { echo "foxglove.client: FAIL: $tool is missing (apt-get install -y nodejs npm)" >&2; exit 1; }
done
mkdir -p "$work"
if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" ||
   [[ ! -d $work/node_modules/@foxglove/ws-protocol ]]; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  (cd "$work" && { npm ci --offline --no-audit --no-fund --ignore-scripts 2>/dev/null ||
                   npm ci --no-audit --no-fund --ignore-scripts; })
fi
exec node "$here/client_test.mjs" --fovea "$fovea" --work "$work"
