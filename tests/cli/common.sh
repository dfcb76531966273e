# Shared by the CLI test scripts (sourced, after `set -u` and `fovea=$1`): a scratch folder
# removed on exit, pass/fail counters, and the two checks.

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
passes=0
pass() { echo "ok: $1"; passes=$((passes + 1)); }
fail() { echo "FAILED: $1"; failures=$((failures + 1)); }

# expect_ok NAME CMD...: exit 0
expect_ok() {
  local name=$1; shift
  if "$@" >"$work/out" 2>&1; then pass "$name"; else fail "$name (exit $?)"; cat "$work/out"; fi
}
# expect_error NAME CODE PATTERN CMD...: exit CODE and stderr/stdout contain PATTERN
expect_error() {
  local name=$1 code=$2 pattern=$3; shift 3
  "$@" >"$work/out" 2>&1
  local rc=$?
  if [[ $rc -eq $code ]] && grep -q -- "$pattern" "$work/out"; then pass "$name"
  else fail "$name (exit $rc, wanted $code and '$pattern')"; cat "$work/out"; fi
}
