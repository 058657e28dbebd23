#!/bin/bash
# `tiledem loop` on data with an effect nobody declared, and on data without one.
# Truth: tiledem itself, tests/inputs/small_press.yaml with four servo cycles (20 <-> 5 kPa), at
# k1 = 2000 N/m. "hidden": the hysteretic normal contact switched on (Walton-Braun/Luding,
# k2/k1 = 3); "control": the plain linear contact. Each gives a fitted dataset (per cycle the loading
# and the unloading secant modulus and the irreversible strain: three curves against the cycle
# number, 12 channels) and a held-out one (the same at 40 kPa). A measurement is the mean of three
# specimens (truth seeds 11-13; CLI_LOOP_TRUTH_SEEDS), every model value the mean of three others
# (the loop's --seeds 1,2,3; CLI_LOOP_SEEDS), so that no specimen is shared. Noise: Gaussian, seeded,
# 5 % of each modulus and 25 % of each irreversible strain; stated uncertainties 7 % and 45 % (the
# noise and the truth's specimen scatter, below). The loop calibrates k_n alone (the declared linear
# model), then:
#  - hidden: the residual must be structured, `hysteretic` must be among the three best-ranked by the
#    trace and, of those recalibrated (--try 3), have the lowest BIC; adding it must lower BIC and
#    the held-out chi^2, and the fitted k2/k1 must be 3 within the tolerance below; `hertz` (which
#    replaces the declared k_n by the modulus), when recalibrated, must be fitted with E alone;
#  - hidden: every candidate of assets/candidates/compression.yaml is traced (its signature run on this
#    case completed: none refused, none failed);
#  - control: the residual must be random within the uncertainty and nothing added (no trace run).
# Bad input (a candidate key the case refuses) exits 2 before anything runs.
# Usage: cli_loop.sh PATH/TO/tiledem REPO_ROOT
# CLI_LOOP_KEEP=DIR: work in DIR and keep it (to read the reports)
source "$(dirname "$0")/lib/loop_setup.sh" || { echo "FAIL: cannot read $(dirname "$0")/lib/loop_setup.sh" >&2; exit 2; }

cp "$repo/tests/inputs/small_press.yaml" press.yaml
cands="$repo/assets/candidates/compression.yaml"
four='walls.1.motion.cycles=4'
hyst=(--set contact.normal=hysteretic --set 'pairs.*.k2_over_k1=3')
truth_seeds=(${CLI_LOOP_TRUTH_SEEDS:-11 12 13})
truth() {  # name, extra --set ...: one specimen per truth seed
  local n=$1; shift
  for sd in "${truth_seeds[@]}"; do
    "$tiledem" run press.yaml --set "$four" --set 'pairs.*.kn_N_m=2000' "$@" --set seed=$sd --out "truth_${n}_s$sd" \
      --threads 1 --no-plots > "truth_${n}_s$sd.log" 2>&1 || { cat "truth_${n}_s$sd.log"; fail "the truth run $n (seed $sd) failed"; }
  done
}
truth hidden "${hyst[@]}" & t1=$!
truth hidden40 "${hyst[@]}" --set walls.1.motion.target_high_Pa=40000 & t2=$!
wait_ok $t1 $t2
truth control & t1=$!
truth control40 --set walls.1.motion.target_high_Pa=40000 & t2=$!
wait_ok $t1 $t2

dataset_source=tests/scripts/cli_loop.sh
source "$repo/tests/scripts/lib/press_dataset.sh"
dataset hidden truth_hidden "" 1
dataset hidden40 truth_hidden40 ", 'walls.1.motion.target_high_Pa=40000'" 2
dataset control truth_control "" 3
dataset control40 truth_control40 ", 'walls.1.motion.target_high_Pa=40000'" 4

# Bad input: a candidate key the case refuses; nothing runs
sed 's/k2_over_k1=3/k2_over_k1=0.5/' "$cands" > bad.yaml
set +e
"$tiledem" loop hidden --params 'pairs.*.kn_N_m=log[1000,8000]' --candidates bad.yaml --out badout > bad.log 2>&1; rc=$?
set -e
[ "$rc" = 2 ] && grep -q "bad.yaml:.*hysteretic.*k2_over_k1" bad.log && [ ! -d badout/before ] ||
  { cat bad.log; fail "a refused candidate setting not refused before running (exit $rc)"; }
# A malformed candidates file: every problem named with its line, nothing run
cat > bad2.yaml <<'YAML'
candidates:
  - name: a
    source: s
    set: ['contact.normal']
    nominal: ['pairs.*.friction=0.4']
    params: ['pairs.*.friction=[0,1]']
    replaces: ['pairs.*.kn_N_m=3']
    extra: 1
YAML
set +e
"$tiledem" loop hidden --params 'pairs.*.kn_N_m=log[1000,8000]' --candidates bad2.yaml --out badout2 > bad2.log 2>&1; rc=$?
set -e
[ "$rc" = 2 ] && [ ! -d badout2/before ] && grep -q "bad2.yaml:4: candidates.0.set: expected \`key.path=value\` or \`~key.path\`" bad2.log &&
  grep -q "bad2.yaml:7: candidates.0.replaces: expected a parameter key path" bad2.log &&
  grep -q "bad2.yaml:8: candidates.0.extra: unknown key" bad2.log ||
  { cat bad2.log; fail "a malformed candidates file not refused with its lines (exit $rc)"; }

# One pass (--max-effects 1): the hidden set holds one effect, and a second pass (a trace of the three
# candidates left, recalibrations with three parameters) would cost minutes, under ASan more; the passes
# are tested in [loop] and shown on two hidden effects by tools/loop/press_two_effects.sh.
# Under the sanitizers (tools/test-sanitize.sh sets TILEDEM_SANITIZED; runs are ~4.5 times slower
# there) the same pipeline runs with two seeds and one recalibration, and only its completion and
# outputs are checked: that pass is for memory errors and undefined behaviour; the verdicts need the
# three replicates and are checked by the plain pass.
if [ -n "${TILEDEM_SANITIZED:-}" ]; then seeds=1,2; tries=1; else seeds=${CLI_LOOP_SEEDS:-1,2,3}; tries=3; fi
loop() {  # name
  run_loop "loop_$1" "$1" --held-out "${1}40" --params 'pairs.*.kn_N_m=log[1000,8000]' \
    --candidates "$cands" --budget 5 --budget-after 8 --try $tries --seeds "$seeds" --max-effects 1 --jobs 2
  grep -v "^\[" "loop_$1.log" | grep -v "^ *run " || true
}
loop hidden
loop control
if [ -n "${TILEDEM_SANITIZED:-}" ]; then
  for d in loop_hidden loop_control; do
    for f in report.md loop.json; do [ -s "$d/$f" ] || fail "no $d/$f"; done
  done
  echo "cli_loop: ok (sanitized pass: the loops completed; verdicts checked by the plain pass)"
  exit 0
fi
python3 - loop_hidden/loop.json loop_control/loop.json "$cands" <<'PY'
import json, re, sys
h, c = (json.load(open(p)) for p in sys.argv[1:3])
# Every candidate of the file traced: its signature run completed on this case (none refused or failed)
names = re.findall(r"^\s*-\s*name:\s*(\S+)", open(sys.argv[3]).read(), re.M)
assert sorted(r["name"] for r in h["ranking"]) == sorted(names), (names, h["ranking"])
assert all(r["status"] == "completed" for r in h["ranking"]), h["ranking"]
rb = h["residual_before"]["all fitted"]
print("hidden: before", rb["verdict"], rb["reasons"])
print("hidden: ranking", [(r["name"], round(r["cosine"], 3)) for r in h["ranking"]])
ic = h["information_criteria"]
print("hidden: BIC %.1f -> %.1f, chi2 %.1f -> %.1f, held-out chi2 %.1f -> %.1f; after: %s"
      % (ic["before"]["BIC"], ic["after"]["BIC"], ic["before"]["chi2"], ic["after"]["chi2"],
         h["held_out"]["chi2_before"], h["held_out"]["chi2_after"], h["parameters_after"]))
print("hidden: simulations", h["simulations"], "; control: simulations", c["simulations"])
print("control:", c["residual_before"]["all fitted"]["verdict"], c["residual_before"]["all fitted"]["reasons"],
      "chi2 %.2f dof %d" % (c["residual_before"]["all fitted"]["chi2"], c["residual_before"]["all fitted"]["dof"]))
assert rb["verdict"] == "structured", rb
# --try 3: the three best-ranked that match (cosine >= 0.5) are recalibrated and the lowest BIC is
# judged. The trace's order of the first two or three changes with the specimens (hysteretic or hertz
# first), so the check is that hysteretic is among them and wins on BIC after its fit
rc3 = h["recalibrated"]
print("hidden: recalibrated", [(t["name"], t["parameters"], round(t["chi2"], 1), round(t["BIC"], 1)) for t in rc3])
matching = [r["name"] for r in h["ranking"] if r["cosine"] >= 0.5][:3]
assert [t["name"] for t in rc3] == matching, (rc3, h["ranking"])
assert min(rc3, key=lambda t: t["BIC"])["name"] == "hysteretic", rc3
assert h["added"] == ["hysteretic"], h["conclusion"]
# hertz replaces the declared k_n: when recalibrated (its cosine ranged 0.50-0.93 over the specimens
# tried, once just below the 0.5 that makes it match), its second fit has the modulus alone (p = 1)
hz = [t for t in rc3 if t["name"] == "hertz"]
print("hidden: hertz", "recalibrated" if hz else "not recalibrated (its cosine below 0.5)")
for t in hz:
    assert list(t["parameters_after"]) == ["materials.0.youngs_modulus_Pa"] and t["parameters"] == 1, t
    assert 1e7 <= t["parameters_after"]["materials.0.youngs_modulus_Pa"]["value"] <= 1e9, t
assert ic["after"]["BIC"] < ic["before"]["BIC"] and h["held_out"]["chi2_after"] < h["held_out"]["chi2_before"]
# Recovery: k2/k1 = 3 and k1 = 2000 N/m each within 3 of the second fit's sd, and that sd below 35 % of
# the value (a recovery that says something). Measured over two sets of three truth specimens (seeds
# 11-13, 21-23) and two binaries (round-off-different trajectories): docs/loop.md. The fits put k1
# high (2580-2860 N/m) and k2/k1 low (2.2-2.5), 1-2 sd each: the unloading stiffness k2 = k1 k2/k1 is
# what the data pin best (5600-6600 N/m against 6000).
k21 = h["parameters_after"]["pairs.*.k2_over_k1"]
k1 = h["parameters_after"]["pairs.*.kn_N_m"]
for p, truth in ((k21, 3.0), (k1, 2000.0)):
    assert abs(p["value"] - truth) < 3 * p["sd"] and p["sd"] < 0.35 * p["value"], (p, truth)
assert c["residual_before"]["all fitted"]["verdict"].startswith("random"), c["residual_before"]
assert c["added"] == [] and c["ranking"] == [], c["conclusion"]
PY
for f in report.md loop.json; do [ -f "loop_hidden/$f" ] || fail "no $f"; done

echo "cli_loop: ok"
