#!/usr/bin/env bash
# The main job (the Quick start's first command), short: `fovea demo` with 12 frames a scene
# writes its report with Table 2 and the ablation, every row of it, the "motion" and
# "motion+completion" combinations on each of the six scenes too.
#   demo_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"

expect_ok "demo, 12 frames a scene" "$fovea" demo --out "$work/demo" --frames 12 --warmup 2
expect_ok "demo report has Table 2 and the ablation" bash -c "grep -q '^## Table 2, fovea' '$work/demo/README.md' && grep -q '^## Ablation' '$work/demo/README.md'"
for row in paper +background-mc +refine +completion all motion motion+completion; do
  expect_ok "ablation means row $row" grep -qF "| $row | " "$work/demo/README.md"
done
expect_ok "ablation motion row on each of the six scenes" bash -c "grep -cE '^\| [a-z-]+ \| motion \| ' '$work/demo/README.md' | grep -q '^6$'"
expect_ok "ablation motion+completion row on each of the six scenes" bash -c "grep -cE '^\| [a-z-]+ \| motion\+completion \| ' '$work/demo/README.md' | grep -q '^6$'"
expect_ok "demo results.json holds the ablation" grep -q '"name": "motion"' "$work/demo/results.json"

echo "$passes passed, $failures failed"
[[ $failures -eq 0 && $passes -gt 0 ]]
