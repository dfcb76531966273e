#!/usr/bin/env bash
# CTest viewer.browser: installs playwright-core (pinned by package-lock.json) into WORK with
# npm ci (offline first, from npm's cache), then runs browser_test.mjs against FOVEA.
# Fails, never skips, when node, npm or chromium is missing (scripts/setup.sh installs them).
# usage: browser_test.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../support/npm_packages.sh"
chromium=${CHROMIUM:-/usr/bin/chromium}
[[ -x $chromium ]] ||
  { echo "viewer.browser: FAIL: no chromium at $chromium (apt-get install -y chromium)" >&2; exit 1; }
npm_packages viewer.browser "$here" "$work" playwright-core
exec node "$here/browser_test.mjs" --fovea "$fovea" --work "$work" --chromium "$chromium"
