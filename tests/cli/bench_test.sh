#!/usr/bin/env bash
# Smoke test of `fovea bench --quick`: it runs, prints the stage table with the machine and the
# peers, the quality and targets tables, and writes JSON with every stage.
#   bench_test.sh /path/to/fovea
set -u
fovea=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() {  # check NAME CMD...
  local name=$1; shift
  if "$@"; then echo "ok: $name"; else echo "FAILED: $name"; failures=$((failures + 1)); fi
}

"$fovea" bench --quick --json "$work/bench.json" >"$work/out" 2>&1
rc=$?
check "bench --quick exits 0" test "$rc" -eq 0
[[ $rc -eq 0 ]] || cat "$work/out"
check "table names the machine" grep -q "cores, build" "$work/out"
check "receiver row" grep -q "^| receiver |" "$work/out"
check "attention row with MOG2" grep -q "^| attention, heuristics | 450x80 |.*x) |" "$work/out"
check "planner row" grep -q "^| planner |" "$work/out"
check "loop rows" grep -q "^| loop, pre-rendered samples |" "$work/out"
check "quality table has mog2" grep -q "^| mog2 |" "$work/out"
check "targets table" grep -q "^| attention (heuristics) <= 0.3 ms" "$work/out"
check "JSON has stages and quality" bash -c "grep -q '\"stages\"' '$work/bench.json' && grep -q '\"knn-range\"' '$work/bench.json'"
"$fovea" bench --repeat 0 >"$work/bad" 2>&1
check "bad --repeat is refused" test $? -ne 0

echo "$((10 - failures)) passed, $failures failed"
[[ $failures -eq 0 ]]
