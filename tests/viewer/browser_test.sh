#!/usr/bin/env bash
# CTest viewer.browser: installs playwright-core (pinned by package-lock.json) into WORK with
# npm ci (offline first, from npm's cache), then runs browser_test.mjs against FOVEA.
# Fails, never skips, when node, npm or chromium is missing (scripts/setup.sh installs them).
# usage: browser_test.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
chromium=${CHROMIUM:-/usr/bin/chromium}
for tool in node npm; do
  command -v "$tool" >/dev/null ||
    { echo "viewer.browser: FAIL: $tool is missing (apt-get install -y nodejs npm)" >&2; exit 1; }
done
[[ -x $chromium ]] ||
  { echo "viewer.browser: FAIL: no chromium at $chromium (apt-get install -y chromium)" >&2; exit 1; }
mkdir -p "$work"
if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" ||
   [[ ! -d $work/node_modules/playwright-core ]]; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  (cd "$work" && { npm ci --offline --no-audit --no-fund --ignore-scripts 2>/dev/null ||
                   npm ci --no-audit --no-fund --ignore-scripts; })
fi
exec node "$here/browser_test.mjs" --fovea "$fovea" --work "$work" --chromium "$chromium"
