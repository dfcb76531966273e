#!/usr/bin/env bash
# `fovea import` end to end: ascii PCD sweeps written here (a spinning lidar's rings at 15 m and
# an object crossing ahead at 6 m), imported, validated by `info`, replayed by `run` and `eval`,
# and bad folders rejected with a clear message and a non-zero exit.
#   import_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"

# sweep K: 16 lasers from +2 to -13 deg, a point every 0.5 deg of azimuth, all at 15 m, plus an
# object of 4 x 4 points at 6 m, 1 deg further left each sweep, and a dummy point at range 0.
write_sweep() {
  awk -v k="$1" 'BEGIN {
    pi = atan2(0, -1); n = 0
    for (l = 0; l < 16; l++) for (a = -179.75; a < 180; a += 0.5) { el[n] = 2 - l; az[n] = a; r[n] = 15; n++ }
    for (i = 0; i < 4; i++) for (j = 0; j < 4; j++) { el[n] = -2 - i; az[n] = -10 + k + 0.5 * j; r[n] = 6; n++ }
    printf "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
    printf "WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n", n + 1, n + 1
    for (p = 0; p < n; p++) {
      e = el[p] * pi / 180; z = az[p] * pi / 180
      printf "%.6f %.6f %.6f %.3f\n", r[p] * cos(e) * cos(z), r[p] * cos(e) * sin(z), r[p] * sin(e), 0.5
    }
    print "0 0 0 0"
  }'
}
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
