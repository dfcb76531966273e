#!/usr/bin/env bash
# A source without ground truth (a range sequence without mask/, as a real recording is):
# run, eval and eval --figures succeed and eval reports what it can measure without labels.
#   no_truth_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"

expect_ok "export" "$fovea" export robot-crossing "$work/seq" --frames 24 --width 183 --height 127
rm -rf "$work/seq/mask"
expect_ok "info: no ground truth" bash -c "'$fovea' info '$work/seq' | grep -q 'ground truth  0 of 24 frames'"
expect_ok "run replays it" "$fovea" run "$work/seq" --quiet
expect_ok "eval --figures succeeds" "$fovea" eval "$work/seq" --frames 24 --warmup 4 --figures "$work/fig" --json "$work/r.json"
cp "$work/out" "$work/eval.txt"
[[ -s "$work/fig/fig5_robot-crossing.png" ]] && pass "figure 5 written" || fail "no figure 5"
[[ -s "$work/fig/fig4_robot-crossing.png" ]] && pass "figure 4 written" || fail "no figure 4"
expect_ok "the label-free table has a measured salient share" bash -c "grep -E '^\| robot-crossing \| no \| 0\.[0-9]{3} \(' '$work/eval.txt'"
expect_ok "JSON: no labelled scores, a label-free salient share and plan share" python3 -c "
import json, sys
r = json.load(open('$work/r.json'))[0]
w = r['with_heuristics']
assert r['has_truth'] is False
assert w['object_saliency'] is None and w['share_of_potential'] is None
u = w['unlabelled']
assert u['salient_share']['count'] == 10, u
assert 0.0 <= u['salient_share']['mean'] <= 1.0, u
assert u['plan_salient']['count'] == 10, u
"

echo "$passes passed, $failures failed"
[[ $failures -eq 0 && $passes -gt 0 ]]
