# Sourced by the tests that drive fovea with real third-party clients (npm packages).
# npm_packages TEST DIR WORK MODULE: fails naming TEST when node or npm is missing (never
# skips; scripts/setup.sh installs them), then installs DIR's package-lock.json into WORK with
# npm ci (offline first, from npm's cache) unless WORK already holds that lock and MODULE.
npm_packages() {
  local test=$1 dir=$2 work=$3 module=$4 tool
  for tool in node npm; do
    command -v "$tool" >/dev/null ||
      { echo "$test: FAIL: $tool is missing (apt-get install -y nodejs npm)" >&2; exit 1; }
  done
  mkdir -p "$work"
  if ! cmp -s "$dir/package-lock.json" "$work/package-lock.json" ||
     [[ ! -d $work/node_modules/$module ]]; then
    cp "$dir/package.json" "$dir/package-lock.json" "$work/"
    (cd "$work" && { npm ci --offline --no-audit --no-fund --ignore-scripts 2>/dev/null ||
                     npm ci --no-audit --no-fund --ignore-scripts; })
  fi
}
