#!/bin/bash
# `tiledem loop` on data that hold two effects nobody declared, in different contact slots: the small
# compression case of tests/scripts/cli_loop.sh (tests/inputs/small_press.yaml, four servo cycles
# 20 <-> 5 kPa, k1 = 2000 N/m) with the hysteretic normal contact (Walton-Braun/Luding, k2/k1 = 3)
# AND pendular liquid bridges (capillary cohesion slot: water, gamma 0.072 N/m, V = 1.8e-13 m^3 =
# 1e-3 of a 0.7 mm granule, wetting angle 60 deg) hidden. The declared model calibrates the linear k_n
# alone; the candidates are assets/candidates/compression.yaml (the capillary one calibrates V and
# theta). Datasets as in cli_loop.sh: per cycle the loading and unloading secant moduli and the
# irreversible strain (12 channels), held out the same at 40 kPa; a measurement is the mean of three
# specimens (truth seeds 11-13; CLI_LOOP_TRUTH_SEEDS), every model value the mean of three others
# (--seeds 1,2,3; CLI_LOOP_SEEDS); noise 5 % (moduli) and 25 % (irreversible strain), stated
# uncertainties 7 % and 45 %.
# Identifiability (measured before this script, three specimens with and without the bridges on top
# of the hysteretic contact, paired): the bridges soften the first loading by 52 +- 5 % and raise the
# irreversible strain of every cycle 2.3-3.9 times (1.7-2.9 times its value above it), far beyond the
# stated 7 % and 45 %; SJKR cohesion at its nominal 2e4 J/m^3 moves every modulus by 4-9 % alike,
# which k_n mimics: so the bridges, not SJKR, are the second effect.
# The loop must add both (in either order; the contact.normal=hertz and cohesion_sjkr candidates are
# skipped as incompatible once the hysteretic contact and the bridges hold their slots), each pass
# lowering BIC and the held-out chi^2. Not in the suite: measured (docs/loop.md) it does not pass yet:
# one level fitted (PRESS_TWO_ONE_LEVEL=1 CLI_LOOP_TRY=2): the hysteretic contact kept, then the residual
# random (120 runs, 6.4 CPU minutes); two levels (--try 1): capillary, then Hertz kept (the hysteretic
# contact then skipped), stopped at 29 CPU minutes in pass 3. CLI_LOOP_TRY=2 on two levels (2026-12-25):
# the hysteretic contact kept in pass 1 (BIC 78.0 -> 57.8, held-out chi^2 896 -> 15.7; the bridges' fit
# had the lower BIC but a held-out chi^2 of 3071), then in pass 2 no candidate matched (capillary cosine
# 0.07): one effect of two, 249 simulations, about 16 CPU minutes. With the refit search (the same day,
# resumed): pass 2 recalibrated rolling resistance and the bridges anyway; the bridges' fit lowered BIC
# 57.8 -> 19.2 (fitted chi^2 51.4 -> 6.5) but put V at its lower bound and raised the held-out chi^2
# 15.7 -> 42.3: refused. 411 simulations, about 30 CPU minutes (docs/loop.md). With calibrate's default
# budget (10 design points per parameter, no --budget-after since 2026-12-25; CLI_LOOP_TRY=2): the
# hysteretic contact kept in pass 1 (BIC 211.4 -> 16.9, held-out chi^2 1104 -> 46.0), then the fitted
# residual random (chi^2 10.6 for 22 dof): one effect of two, 417 simulations, 1548 s CPU; with
# PRESS_TWO_HELD=40 the same first pass, and no second effect (docs/loop.md).
# Usage: tools/loop/press_two_effects.sh build/src/tiledem .   (CLI_LOOP_KEEP=DIR: keep the folder)
source "$(dirname "$0")/../../tests/scripts/lib/loop_setup.sh" || { echo "FAIL: cannot read the loop scripts' setup (run this script from its place in the repository)" >&2; exit 2; }

cp "$repo/tests/inputs/small_press.yaml" press.yaml
cands="$repo/assets/candidates/compression.yaml"
four='walls.1.motion.cycles=4'
hidden=(--set contact.normal=hysteretic --set 'pairs.*.k2_over_k1=3'
        --set contact.cohesion=capillary --set 'pairs.*.surface_tension_N_m=0.072' --set 'pairs.*.liquid_volume_m3=1.8e-13'
        --set 'pairs.*.contact_angle_deg=60')
truth_seeds=(${CLI_LOOP_TRUTH_SEEDS:-11 12 13})
truth() {  # name, extra --set ...: one specimen per truth seed
  local n=$1; shift
  for sd in "${truth_seeds[@]}"; do
    [ -f "truth_${n}_s$sd/compression_cycles.csv" ] && continue
    "$tiledem" run press.yaml --set "$four" --set 'pairs.*.kn_N_m=2000' "$@" --set seed=$sd --out "truth_${n}_s$sd" \
      --threads 1 --no-plots > "truth_${n}_s$sd.log" 2>&1 || { cat "truth_${n}_s$sd.log"; fail "the truth run $n (seed $sd) failed"; }
  done
}
truth two "${hidden[@]}" & t1=$!
truth two40 "${hidden[@]}" --set walls.1.motion.target_high_Pa=40000 & t2=$!
wait_ok $t1 $t2
[ -n "${PRESS_TWO_ONE_LEVEL:-}" ] || truth two10 "${hidden[@]}" --set walls.1.motion.target_high_Pa=10000

dataset_source=tools/loop/press_two_effects.sh
source "$repo/tests/scripts/lib/press_dataset.sh"
dataset two truth_two "" 1
dataset two40 truth_two40 ", 'walls.1.motion.target_high_Pa=40000'" 2
[ -n "${PRESS_TWO_ONE_LEVEL:-}" ] || dataset two10 truth_two10 ", 'walls.1.motion.target_high_Pa=10000'" 3
# Fitted: 20 and 40 kPa, held out 10 kPa (the bridges' share of a contact's force falls with the load,
# the hysteretic contact's is the same at every load: two levels tell them apart); PRESS_TWO_ONE_LEVEL=1:
# 20 kPa fitted, 40 kPa held out (docs/loop.md: the hysteretic contact alone then absorbs the bridges)
# PRESS_TWO_HELD=40: 10 and 20 kPa fitted, 40 kPa held out (the bridges show most at the low loads)
if [ -n "${PRESS_TWO_ONE_LEVEL:-}" ]; then fit=(two); held=(--held-out two40); out=loop_two
elif [ "${PRESS_TWO_HELD:-10}" = 40 ]; then fit=(two10 two); held=(--held-out two40); out=loop_two2h40
else fit=(two two40); held=(--held-out two10); out=loop_two2; fi

# The calibrations' budgets: calibrate's default, 10 design points per parameter fitted
# (CLI_LOOP_BUDGET, CLI_LOOP_BUDGET_AFTER: a fixed number instead)
run_loop $out "${fit[@]}" "${held[@]}" --params 'pairs.*.kn_N_m=log[1000,8000]' \
  --candidates "$cands" ${CLI_LOOP_BUDGET:+--budget $CLI_LOOP_BUDGET} ${CLI_LOOP_BUDGET_AFTER:+--budget-after $CLI_LOOP_BUDGET_AFTER} --try "${CLI_LOOP_TRY:-1}" --seeds "${CLI_LOOP_SEEDS:-1,2,3}" --jobs 2 \
  ${CLI_LOOP_MAX_EFFECTS:+--max-effects $CLI_LOOP_MAX_EFFECTS}
grep -E "^(== loop pass|loop( pass [0-9]+)?:)|cosine|after its fit|skipped|s wall" $out.log || true
python3 - $out/loop.json <<'PY'
import json, sys
h = json.load(open(sys.argv[1]))
for p in h["passes"]:
    r = p["residual"]["all fitted"]
    print(f"pass {p['pass']} from {p['model']}: residual chi2 {r['chi2']:.1f} / {r['dof']} ({r['verdict']}); "
          f"ranking {[(x['name'], round(x['cosine'], 3) if x['status'] == 'completed' else x['status']) for x in p['ranking']]}")
    print(f"  recalibrated {[(t['name'], round(t['chi2'], 1), round(t['BIC'], 1), round(t['held_out_chi2'], 1)) for t in p['recalibrated']]}")
    print(f"  {p['conclusion']}; chi2 {p['chi2']}, held-out {p['held_out_chi2']}, by dataset {p['chi2_by_dataset']}; {p['simulations']} simulations")
print("added", h["added"], "; stopped:", h["stopped"], "; after:", h["parameters_after"], "; simulations", h["simulations"])
assert sorted(h["added"]) == ["capillary", "hysteretic"], h["conclusion"]
for p in h["passes"]:
    if p["added"]:
        assert p["BIC"]["after"] < p["BIC"]["before"] and p["held_out_chi2"]["after"] < p["held_out_chi2"]["before"], p
# The slots: with the hysteretic contact kept, hertz (contact.normal) is skipped, never traced; with the
# bridges kept, cohesion_sjkr (contact.cohesion)
for p in h["passes"][1:]:
    for x in p["ranking"]:
        if (x["name"] == "hertz" and "hysteretic" in p["model"]) or (x["name"] == "cohesion_sjkr" and "capillary" in p["model"]):
            assert x["status"].startswith("skipped"), x
PY
echo "press_two_effects: ok"
