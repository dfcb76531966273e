#!/usr/bin/env bash
# Named methods: `--method paper` reproduces the paper's Table 2 exactly as it was before the
# methods existed (the figures in eval_paper_figures.json, times left out), the default is
# `motion` (with the scan ego-motion where a source has no odometry), and an unknown method is
# an error naming it.
#   method_test.sh /path/to/fovea
set -u
fovea=$1
source "$(dirname "$0")/common.sh"
expected="$(dirname "$0")/eval_paper_figures.json"

expect_ok "eval, the five paper scenes, --method paper" \
  "$fovea" eval 0 1 2 3 4 --method paper --json "$work/paper.json"
expect_ok "--method paper gives the pinned Table 2 figures" python3 - "$expected" "$work/paper.json" <<'PY'
import json, sys
want, got = (json.load(open(p)) for p in sys.argv[1:3])
bad = []
def same(w, g, path):
    if isinstance(w, dict):
        for k, v in w.items():
            if not isinstance(g, dict) or k not in g: bad.append(f"{path}.{k} missing"); continue
            same(v, g[k], f"{path}.{k}")
    elif isinstance(w, list):
        if not isinstance(g, list) or len(g) != len(w): bad.append(f"{path}: length"); return
        for i, (a, b) in enumerate(zip(w, g)): same(a, b, f"{path}[{i}]")
    elif isinstance(w, float) or isinstance(g, float):
        if g is None or abs(float(w) - float(g)) > 2e-6: bad.append(f"{path}: {g} != {w}")
    elif w != g: bad.append(f"{path}: {g} != {w}")
same(want, got, "")
print("\n".join(bad[:20]) if bad else "same figures")
sys.exit(1 if bad else 0)
PY
expect_ok "the default method is motion" bash -c \
  "'$fovea' eval 0 --frames 12 --warmup 2 | grep -q 'attention background-mc'"
expect_ok "a flag overrides the method's choice" bash -c \
  "'$fovea' eval 0 --frames 12 --warmup 2 --attention background | grep -q 'attention background,'"
# The motion method estimates the ego-motion from the scans where a source has no odometry
# (--ego-motion auto): the withheld-odometry scene's static room is not salient; off, it is.
expect_ok "motion: the scan ego-motion on a source without odometry" \
  "$fovea" eval odometry-withheld --frames 30 --warmup 6 --json "$work/auto.json"
expect_ok "motion: --ego-motion off overrides it" \
  "$fovea" eval odometry-withheld --frames 30 --warmup 6 --ego-motion off --json "$work/off.json"
expect_ok "motion: less background saliency with the estimate than without" \
  python3 - "$work/auto.json" "$work/off.json" <<'PY'
import json, sys
auto, off = (json.load(open(p))[0]["with_heuristics"]["background_saliency"]["mean"]
             for p in sys.argv[1:3])
print(f"background saliency {auto} (default) against {off} (--ego-motion off)")
sys.exit(0 if auto < 0.5 * off else 1)
PY
expect_error "an unknown method is named" 2 "unknown method 'nope'" \
  "$fovea" eval 0 --frames 12 --method nope

echo "$passes passed, $failures failed"
[[ $failures -eq 0 && $passes -gt 0 ]]
