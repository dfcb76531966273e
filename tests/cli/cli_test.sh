#!/usr/bin/env bash
# End-to-end test of the fovea command as a user runs it: export a built-in scene as a range
# sequence, validate it, preview it, replay it through the loop and evaluate it, and check that
# bad input gives a clear error and a non-zero exit (never a crash).
#   cli_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"

expect_ok "scenes lists the paper's five" bash -c "'$fovea' scenes | grep -c 'robot-\|manipulator' | grep -q '^5$'"
expect_ok "export" "$fovea" export robot-crossing "$work/seq" --frames 24 --width 183 --height 127
expect_ok "info validates the export" bash -c "'$fovea' info '$work/seq' | grep -q 'ground truth  24 of 24 frames'"
expect_error "export refuses to overwrite" 3 "already holds a range sequence" "$fovea" export 0 "$work/seq" --frames 2
expect_ok "preview of the sequence" "$fovea" preview "$work/seq" --frames 0,12 --out "$work/png"
[[ -s "$work/png/robot-crossing_000012.png" ]] && pass "preview wrote a PNG" || fail "preview wrote no PNG"
expect_ok "run replays the sequence" bash -c "'$fovea' run '$work/seq' --quiet | grep -q 'zoomed frames with the object'"
expect_ok "eval of a scene and a sequence, JSON" "$fovea" eval 0 "$work/seq" --frames 24 --json "$work/r.json"
expect_ok "JSON has both sources" bash -c "grep -c '\"without_heuristics\"' '$work/r.json' | grep -q '^2$'"
expect_ok "eval figures of a chosen frame" "$fovea" eval 0 --frames 12 --figures "$work/fig" --figure-frame 5
[[ -s "$work/fig/fig4_robot-crossing.png" ]] && pass "figure 4 of frame 4 written" || fail "no figure 4"

# export writes the field of the scene's own scanner (street-traffic's looks 5 deg down), and
# takes the field's centre and size like import.
expect_ok "export street-traffic" "$fovea" export street-traffic "$work/st" --frames 2
expect_ok "export keeps the scanner's off-centre field" python3 -c "
import json; m = json.load(open('$work/st/sequence.json'))
p = m['projection']
assert (p['fov_h_deg'], p['fov_v_deg'], p['el_center_deg'], p['az_center_deg']) == (90, 40, -5, 0), p
assert (m['width'], m['height']) == (366, 163), m  # the default grid's spacing over 90 x 40 deg
"
expect_ok "export with the scanner's field given explicitly" "$fovea" export street-traffic "$work/st_explicit" --frames 2 --fov-h 90 --fov-v 40 --az-center 0 --el-center -5
expect_ok "... writes the same pixels" cmp "$work/st/range/000001.png" "$work/st_explicit/range/000001.png"
expect_ok "export centred on 0/0 instead" "$fovea" export street-traffic "$work/st_level" --frames 2 --el-center 0
expect_error "... writes other pixels" 1 "differ" cmp "$work/st/range/000001.png" "$work/st_level/range/000001.png"
expect_ok "export with another field" bash -c "'$fovea' export 0 '$work/moved' --frames 2 --fov-h 60 --fov-v 30 --az-center 10 --el-center -4.75 --width 120 && '$fovea' info '$work/moved' | grep -q 'spherical 60 x 30 deg, centre az 10 el -4.75 deg' && '$fovea' info '$work/moved' | grep -q 'image         120 x 122'"
expect_error "export refuses a field beyond +-90 deg" 2 "export.el_center_deg" "$fovea" export 0 "$work/bad_field" --frames 2 --el-center 80

# Bad input: a clear message and a non-zero exit.
expect_error "unknown scene" 2 "valid" "$fovea" run no-such-scene
expect_error "missing folder" 3 "no such range-sequence folder" "$fovea" info "$work/none"
printf '{ "format": "range-sequence/1", "frames": ' >"$work/seq/sequence.json"
expect_error "broken sequence.json" 3 "sequence.json" "$fovea" info "$work/seq"
expect_error "bad option value" 2 "pipeline_depth" "$fovea" run 0 --pipeline-depth 99
expect_error "bad frame list" 105 "--frames" "$fovea" preview 0 --frames 0,x
expect_error "figure frame beyond the sequence" 2 "figure-frame: 40 is beyond robot-crossing's 12 frames" "$fovea" eval 0 --frames 12 --figures "$work/fig" --figure-frame 40
expect_ok "eval with zoom refinement" "$fovea" eval 0 --frames 12 --refine --flyback-ms 2
expect_ok "run with zoom refinement" bash -c "'$fovea' run 0 --frames 12 --refine --quiet | grep -q 'zoomed frames with the object'"
expect_ok "eval with refinement and its margin" "$fovea" eval 4 --frames 12 --refine --refine-margin-deg 0.1 --flyback-ms 2
expect_error "refinement tolerance out of range" 2 "loop.refine.range_tolerance_m" "$fovea" eval 0 --frames 4 --refine-tolerance-m 0
expect_ok "eval with surface completion" bash -c "'$fovea' eval 4 --frames 14 --complete --json '$work/complete.json' >/dev/null && grep -q object_saliency '$work/complete.json'"
expect_error "completion parameter out of range" 2 "attention.completion.max_slope" "$fovea" eval 0 --frames 4 --complete --set attention.completion.max_slope=-1
expect_error "figure frame without figures" 107 "figure-frame requires --figures" "$fovea" eval 0 --frames 12 --figure-frame 4
expect_ok "--set before the sources, twice" "$fovea" eval --set attention.background.min_component_pixels=10 --set planner.multi.min_outside_share=0.02 0 --frames 12
expect_error "--set unknown name" 105 "unknown parameter \"no.such\"" "$fovea" eval 0 --frames 12 --set no.such=1
expect_error "--set out of range" 2 "min_component_cols" "$fovea" run 0 --set attention.background.min_component_cols=0

echo "$passes passed, $failures failed"
[[ $failures -eq 0 ]]
