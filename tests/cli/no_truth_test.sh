#!/usr/bin/env bash
# A source without ground truth (a range sequence without mask/, as a real recording is, and
# lidar sweeps imported without labels): run, eval, eval --figures and demo succeed and report
# what they can measure without labels.
#   no_truth_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"
source "$(dirname "$0")/sweeps.sh"  # write_sweep K

expect_ok "export" "$fovea" export robot-crossing "$work/seq" --frames 24 --width 183 --height 127
rm -rf "$work/seq/mask"
expect_ok "info: no ground truth" bash -c "'$fovea' info '$work/seq' | grep -q 'ground truth  0 of 24 frames'"
expect_ok "run replays it" "$fovea" run "$work/seq" --quiet
expect_ok "run --http on a short recording says how to watch it" bash -c "
  '$fovea' run '$work/seq' --quiet --http 127.0.0.1:0 2>&1 | grep -q 'no page was connected while the 24 frames ran'"
expect_ok "... and not when told to hold" bash -c "
  ! '$fovea' run '$work/seq' --quiet --http 127.0.0.1:0 --hold-s 0.1 2>&1 | grep -q 'no page was connected'"
expect_ok "eval --figures succeeds" "$fovea" eval "$work/seq" --frames 24 --warmup 4 --figures "$work/fig" --json "$work/r.json"
cp "$work/out" "$work/eval.txt"
[[ -s "$work/fig/fig5_robot-crossing.png" ]] && pass "figure 5 written" || fail "no figure 5"
[[ -s "$work/fig/fig4_robot-crossing.png" ]] && pass "figure 4 written" || fail "no figure 4"
expect_ok "the label-free table has a measured salient share" bash -c "grep -E '^\| robot-crossing \| no \| 0\.[0-9]{3} \(' '$work/eval.txt'"
expect_ok "eval: no Table 2 and no recall by direction of blanks, 'No labels' said once" bash -c "
  ! grep -q 'Table 2' '$work/eval.txt' && ! grep -q 'recall by direction along' '$work/eval.txt' &&
  [[ \$(grep -c '^No labels: robot-crossing ' '$work/eval.txt') == 1 ]]"
expect_ok "JSON: no labelled scores, a label-free salient share and plan share, per frame too" python3 -c "
import json, sys
r = json.load(open('$work/r.json'))[0]
w = r['with_heuristics']
assert r['has_truth'] is False
assert w['object_saliency'] is None and w['share_of_potential'] is None
u = w['unlabelled']
assert u['salient_share']['count'] == 10, u
assert 0.0 <= u['salient_share']['mean'] <= 1.0, u
assert u['plan_salient']['count'] == 10, u
f = w['unlabelled_frames']  # the frames the means are over
assert len(f) == 10 and all(x['frame'] % 2 == 0 for x in f), f
assert abs(sum(x['salient_share'] for x in f) / 10 - u['salient_share']['mean']) < 1e-12, f
b = [x['band_extent_deg'] for x in f if x['plan_salient']]
assert len(b) == u['band_extent_deg']['count'] and abs(sum(b) / len(b) - u['band_extent_deg']['mean']) < 1e-9, f
"

# demo on it: the label-free table, no Table 2 of blanks, the figures, a report folder.
expect_ok "demo of the sequence" "$fovea" demo "$work/seq" --out "$work/demo" --frames 24 --warmup 4
cp "$work/out" "$work/demo.txt"
expect_ok "demo prints the label-free table with a measured salient share" grep -qE '^\| robot-crossing \| no \| 0\.[0-9]{3} \(' "$work/demo.txt"
expect_ok "demo prints no Table 2" bash -c "! grep -q 'Table 2' '$work/demo.txt'"
expect_ok "demo report: label-free tables of both methods, no Table 2, no ablation" bash -c "
  md='$work/demo/README.md'
  grep -q '^## Without labels, method .motion.' \"\$md\" && grep -q '^## Without labels, method .paper.' \"\$md\" &&
  ! grep -q 'Table 2' \"\$md\" && grep -q 'No ablation: its scores need ground truth' \"\$md\" &&
  grep -q 'figures/fig4_robot-crossing.png' \"\$md\""
[[ -s "$work/demo/figures/fig4_robot-crossing.png" && -s "$work/demo/figures/fig5_robot-crossing.png" ]] \
  && pass "demo wrote figures 4 and 5" || fail "demo wrote no figures"
expect_ok "demo results.json: label-free scores, no ablation" python3 -c "
import json
r = json.load(open('$work/demo/results.json'))
assert r['ablation'] is None, r['ablation']
s = r['sources'][0]
assert s['has_truth'] is False and s['with_heuristics']['unlabelled']['salient_share']['count'] == 10, s
"
expect_ok "demo of a scene and the sequence" "$fovea" demo 0 "$work/seq" --out "$work/mixed" --frames 12 --warmup 2 --no-ablation
expect_ok "... Table 2 has the scene only, the label-free table both" bash -c "
  md='$work/mixed/README.md'
  [[ \$(sed -n '/^## Table 2, fovea, method .motion./,/^## /p' \"\$md\" | grep -c '^| robot-crossing |') == 1 ]] &&
  sed -n '/^## Without labels, method .motion./,/^## /p' \"\$md\" | grep -q '^| robot-crossing | yes |' &&
  sed -n '/^## Without labels, method .motion./,/^## /p' \"\$md\" | grep -q '^| robot-crossing | no |'"
expect_ok "eval of a scene and the sequence" "$fovea" eval 0 "$work/seq" --frames 12 --warmup 2
cp "$work/out" "$work/mixed_eval.txt"
expect_ok "... Table 2 and the recall by direction list the scene only, the label-free table both" bash -c "
  [[ \$(sed -n '/^Table 2/,/^No labels/p' '$work/mixed_eval.txt' | grep -c '^| robot-crossing |') == 1 ]] &&
  [[ \$(sed -n '/^Object recall by direction/,/^Stage times/p' '$work/mixed_eval.txt' | grep -c '^| robot-crossing |') == 1 ]] &&
  sed -n '/^Without labels/,/^Object recall/p' '$work/mixed_eval.txt' | grep -q '^| robot-crossing | yes |' &&
  sed -n '/^Without labels/,/^Object recall/p' '$work/mixed_eval.txt' | grep -q '^| robot-crossing | no |'"
expect_error "demo: sources or --all-scenes, not both" 108 "excludes" "$fovea" demo 0 --all-scenes

# Sweeps imported without labels or poses, straight into the demo.
mkdir -p "$work/sweeps"
for k in $(seq 0 11); do write_sweep "$k" >"$work/sweeps/$(printf %06d "$k").pcd"; done
expect_ok "import the sweeps" "$fovea" import "$work/sweeps" "$work/swept" --frame-rate 10
expect_ok "eval of the import (moving, no poses, --ego-motion off) names --ego-motion auto" bash -c "
  '$fovea' eval '$work/swept' --warmup 2 --ego-motion off 2>&1 | grep -q 'reports no pose.*--ego-motion auto'"
expect_ok "... not when the motion is estimated (the default)" bash -c "
  ! '$fovea' eval '$work/swept' --warmup 2 2>&1 | grep -q 'reports no pose'"
expect_ok "... nor for a moving sensor's sequence with poses" bash -c "
  '$fovea' export robot-crossing-moving '$work/moving' --frames 8 --width 92 --height 64 >/dev/null &&
  grep -q '\"camera_motion\": \"moving\"' '$work/moving/sequence.json' && [[ -s '$work/moving/poses.txt' ]] &&
  ! '$fovea' eval '$work/moving' --warmup 2 2>&1 | grep -q 'reports no pose'"
expect_ok "demo of the import with --ego-motion off warns of the missing poses once, not per method" bash -c "
  [[ \$('$fovea' demo '$work/swept' --out '$work/swept_off' --warmup 2 --ego-motion off 2>&1 | grep -c 'reports no pose') == 1 ]]"
expect_ok "demo of the import" "$fovea" demo "$work/swept" --out "$work/swept_demo" --warmup 2
cp "$work/out" "$work/swept_demo.txt"
expect_ok "... label-free row of the import, figures" bash -c "
  grep -qE '^\| sweeps \| no \| 0\.[0-9]{3} \(' '$work/swept_demo.txt' && ! grep -q 'Table 2' '$work/swept_demo/README.md' &&
  ls '$work/swept_demo/figures/' | grep -q '^fig4_.*[.]png\$'"

echo "$passes passed, $failures failed"
[[ $failures -eq 0 && $passes -gt 0 ]]
