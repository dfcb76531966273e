#!/usr/bin/env bash
# CTest foxglove.client: installs Foxglove's client packages (pinned by package-lock.json) into
# WORK with npm ci (offline first, from npm's cache), then runs client_test.mjs against FOVEA.
# Fails, never skips, when node or npm is missing (scripts/setup.sh installs them).
# usage: client_test.sh FOVEA WORK
set -euo pipefail
fovea=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../support/npm_packages.sh"
npm_packages foxglove.client "$here" "$work" @foxglove/ws-protocol
exec node "$here/client_test.mjs" --fovea "$fovea" --work "$work"
