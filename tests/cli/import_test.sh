#!/usr/bin/env bash
# `fovea import` end to end: ascii PCD sweeps written here (a spinning lidar's rings at 15 m and
# an object crossing ahead at 6 m), imported, validated by `info`, replayed by `run` and `eval`,
# and bad folders rejected with a clear message and a non-zero exit.
#   import_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"
source "$(dirname "$0")/sweeps.sh"  # write_sweep K

mkdir -p "$work/sweeps" "$work/empty"
for k in $(seq 0 11); do write_sweep "$k" >"$work/sweeps/$(printf %06d "$k").pcd"; done

expect_ok "import --help lists the options" bash -c "'$fovea' import --help | grep -q -- '--frame-rate' && '$fovea' import --help | grep -q -- '--rows'"
expect_ok "import" bash -c "'$fovea' import '$work/sweeps' '$work/seq' --frame-rate 10 | grep -q '12 dummy points at range 0'"
expect_ok "info validates the import" bash -c "'$fovea' info '$work/seq' | grep -q 'frames        12 at 10 Hz'"
expect_ok "run replays the import" "$fovea" run "$work/seq" --quiet
expect_ok "eval of the import" "$fovea" eval "$work/seq" --frames 12
expect_ok "import with one row per laser" bash -c "'$fovea' import '$work/sweeps' '$work/lasers' --frame-rate 10 --rows lasers | grep -q '16 distinct rings' && '$fovea' info '$work/lasers' | grep -q 'line files    12 frames'"

expect_error "import refuses to overwrite" 3 "already holds a range sequence" "$fovea" import "$work/sweeps" "$work/seq" --frame-rate 10
expect_error "empty folder" 3 "holds no sweep files" "$fovea" import "$work/empty" "$work/out1" --frame-rate 10
expect_error "no frame rate" 2 "give --frame-rate" "$fovea" import "$work/sweeps" "$work/out2"
expect_error "contradictory options" 2 "either --width or --res-h" "$fovea" import "$work/sweeps" "$work/out3" --frame-rate 10 --width 100 --res-h 0.5
head -c 300 "$work/sweeps/000003.pcd" >"$work/sweeps/000012.pcd"
expect_error "truncated sweep" 3 "000012.pcd: .*truncated" "$fovea" import "$work/sweeps" "$work/out4" --frame-rate 10

echo "$passes passed, $failures failed"
[[ $failures -eq 0 ]]
