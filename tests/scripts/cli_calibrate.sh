#!/bin/bash
# `tiledem calibrate` end to end on a dataset that tiledem made itself: the small servo compression
# case tests/inputs/small_press.yaml run at a known stiffness k* = 2000 N/m gives its modulus E*,
# measured as the mean of three specimens (seeds 11-13, as the paper's modulus is a mean of three
# tests); the dataset states that mean's scatter as its uncertainty. It is calibrated over k in
# log[1000, 8000] with a budget of 5 design points (3 in the Latin hypercube, 2 near the first fit),
# every point run on three other specimens (--seeds 1,2,3), so that no specimen is shared with the
# truth. The fitted k must be k* within 3 sd, the sd between 4 and 20 % of k* (argued below),
# calibration.json and report.md must say how many simulations it spent, and a second invocation must
# redo none of them (resumable). Bad input (an unknown metric, a bad range) is refused with exit 2
# before anything runs.
# Usage: cli_calibrate.sh PATH/TO/tiledem REPO_ROOT
set -euo pipefail
tiledem=$(realpath "$1")
repo=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
fail() { echo "FAIL: $*" >&2; exit 1; }

cp "$repo/tests/inputs/small_press.yaml" press.yaml
for sd in 11 12 13; do
  "$tiledem" run press.yaml --set 'pairs.*.kn_N_m=2000' --set seed=$sd --out truth_s$sd --threads 1 --no-plots \
    > truth_s$sd.log 2>&1 || { cat truth_s$sd.log; fail "the run at k* (seed $sd) failed"; }
done
# The measurement: the mean of the three specimens. Its uncertainty: the scatter of a three-specimen
# mean, 5.6 % of E (one specimen's sd 9.7 % over seeds 11-16 at k*: 0.973, 1.114, 1.065, 0.852, 0.943,
# 1.067 MPa; / sqrt(3))
E=$(python3 -c 'import json
print(repr(sum(json.load(open("truth_s%d/summary.json" % s))["metrics"]["compression_E_Pa"] for s in (11, 12, 13)) / 3))')
echo "E(k* = 2000 N/m) = $E Pa (mean of seeds 11-13)"

mkdir ds
cat > ds/dataset.yaml <<EOF
source: made by tiledem run tests/inputs/small_press.yaml at pairs.*.kn_N_m = 2000, mean of seeds 11-13 (tests/scripts/cli_calibrate.sh)
case: ../press.yaml
observables:
  - {metric: compression_E_Pa, value: $E, uncertainty: $(python3 -c "print(0.056 * $E)"), unit: Pa}
EOF

# Bad input: nothing runs
mkdir bad
sed 's/compression_E_Pa/compression_E_MPa/' ds/dataset.yaml > bad/dataset.yaml
set +e
"$tiledem" calibrate bad --params 'pairs.*.kn_N_m=log[1000,8000]' --out badout > bad.log 2>&1; rc=$?
set -e
[ "$rc" = 2 ] && grep -q "bad/dataset.yaml:4:.*unknown metric .compression_E_MPa." bad.log && [ ! -d badout/runs ] ||
  { cat bad.log; fail "an unknown metric not refused before running (exit $rc)"; }
set +e
"$tiledem" calibrate ds --params 'pairs.*.kn_N_m=[6000,1000]' --out badout > bad.log 2>&1; rc=$?
set -e
[ "$rc" = 2 ] && grep -q "lower bound must be below" bad.log || { cat bad.log; fail "a reversed range not refused"; }

"$tiledem" calibrate ds --params 'pairs.*.kn_N_m=log[1000,8000]' --budget 5 --seeds 1,2,3 --jobs 2 --no-plots --out cal > cal.log 2>&1 ||
  { cat cal.log; fail "the calibration failed"; }
cat cal.log
[ -f cal/report.md ] || fail "no report.md"
grep -q "## Fitted parameters" cal/report.md || fail "report.md has no fitted parameters"
# The tolerance: three times the fit's own standard deviation (a 0.3 % chance to fail on Gaussian
# scatter). The runs are not a smooth E(k): each specimen rearranges differently, so E scatters by
# about 10 % between specimens (above) and a point's three-specimen mean by 5.6 %; the surrogate's
# noise takes what of that scatter the 15 runs show, and the fit's sd includes it. The lower bound on
# sd is what the measurement alone allows: 5.6 % of E through E ~ k^0.7, 8 % of k*, less 15 % for the
# surrogate's slope: 6.8 %; a fit that claimed less would be more certain than its data. The upper
# bound: the measurement's 8 % and the model mean's 8 % in quadrature are 11 %, and the surrogate's
# noise estimate from 15 runs may take it to 20 %. Measured on two binaries with round-off-different
# trajectories (two neighbour rebuild criteria): k = 2322 +- 349 N/m (sd 17 %, 0.9 sd from k*) and
# 2235 +- 295 N/m (15 %, 0.8 sd); about 1 min on 2 busy cores.
# One specimen against one specimen gave 1670 +- 74 N/m (4.5 sd off) on one binary and passed on the
# other: the 2 % stated uncertainty was far below the specimens' scatter.
python3 - cal/calibration.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
p = j["parameters"][0]
k, sd = p["value"], p["sd"]
print("fitted k = %.1f +- %.1f N/m (k* = 2000); simulations: %d" % (k, sd, j["simulations"]["runs"]))
assert sd is not None and sd > 0, p
assert abs(k - 2000) < 3 * sd, (k, sd)
assert 0.068 * 2000 < sd < 0.20 * 2000, sd
assert j["simulations"]["runs"] == 15 and j["simulations"]["completed"] == 15, j["simulations"]  # 5 points x 3 seeds
PY

# Resumable: the same command again runs nothing and fits the same
"$tiledem" calibrate ds --params 'pairs.*.kn_N_m=log[1000,8000]' --budget 5 --seeds 1,2,3 --jobs 2 --no-plots --out cal > again.log 2>&1 ||
  { cat again.log; fail "the second invocation failed"; }
grep -q "15 completed before" again.log || { cat again.log; fail "the second invocation did not reuse the runs"; }
python3 - cal/calibration.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["simulations"]
assert s["run_now"] == 0 and s["completed_before"] == 15, s
PY
echo "cli_calibrate: ok"
