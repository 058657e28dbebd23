#!/bin/bash
# `tiledem loop` on a second undeclared effect: capillary cohesion in a repose heap.
# Truth: tiledem itself, tests/inputs/repose_pour.yaml (500 granules of 1.6-2.4 mm poured onto a floor)
# with pendular liquid bridges (capillary slot: water, gamma 0.072 N/m, V = 4.2e-12 m^3, wetting angle
# 80 deg: a bridge about 1.1 times a granule's weight in contact). Datasets: five metrics of the heap
# (the side-view angle, the 3-D surface fit's angle, height, base radius, mean coordination number);
# held out: the same at 800 granules. A measurement is the mean of three specimens (truth seeds 11-13;
# CLI_LOOP_TRUTH_SEEDS), and every model value the mean of three others (the loop's --seeds 1,2,3;
# CLI_LOOP_SEEDS), the simulation's scatter of that mean taken from the replicates. Noise: none added:
# the specimens' scatter is the noise. Stated uncertainties about twice the seed-to-seed sd of one
# specimen of the declared model over three seeds (7, 8, 9 at mu_r 0.19: angle 21.34/21.09/20.87 deg,
# sd 0.24; surface angle sd 0.30 deg; height 7.26/7.93/8.13 mm, sd 0.45 mm; base radius sd 0.1 mm;
# coordination 2.83/2.96/2.68, sd 0.14).
# The declared model calibrates the rolling friction mu_r alone (what the paper fits to the repose angle).
#  - cap: the residual must be structured; of the candidates that match, the --try 2 best are
#    recalibrated and capillary must win on BIC and be added (BIC and the held-out chi^2 fall), with the
#    wetting angle recovered within 6 deg of 80 (2 sd of the fit's 3.0 deg when this was set up). The
#    trace alone ranked the hysteretic contact first (cosine 0.724 against 0.699): the steeper heap and
#    the smaller base are what a larger mu_r cannot give at once, and both candidates give them; the
#    coordination number (3.45 with bridges against 2.6-2.8 without) is what the second fits tell apart.
#  - ctl: the declared model itself (mu_r 0.5, no bridges): random within the uncertainty, nothing added.
# Not in the suite (about 6.5 minutes on 2 cores). docs/loop.md, "liquid bridges hidden in a repose heap":
# with replicates the declared fit runs to a large mu_r (1.33-1.5), where the nominal bridges' signature is
# far outside the linear range, and no candidate matches (capillary cosine 0.2); since the loop's refit
# search (2026-12-25) the two best-ranked are recalibrated anyway and capillary is kept on BIC and the
# held-out chi^2 (theta 85.0 +- 1.1 deg, mu_r 0.50: passes); before it, nothing was added.
# Usage: tools/loop/repose_capillary.sh build/src/tiledem .
# CLI_LOOP_KEEP=DIR: work in DIR and keep it (to read the reports)
source "$(dirname "$0")/../../tests/scripts/lib/loop_setup.sh" || { echo "FAIL: cannot read the loop scripts' setup (run this script from its place in the repository)" >&2; exit 2; }

cp "$repo/tests/inputs/repose_pour.yaml" pour.yaml
cap=(--set contact.cohesion=capillary --set 'pairs.*.surface_tension_N_m=0.072' --set 'pairs.*.liquid_volume_m3=4.2e-12'
     --set 'pairs.*.contact_angle_deg=80')
truth_seeds=(${CLI_LOOP_TRUTH_SEEDS:-11 12 13})
truth() {  # name, --set ...: one specimen per truth seed
  local n=$1; shift
  for sd in "${truth_seeds[@]}"; do
    "$tiledem" run pour.yaml "$@" --set seed=$sd --out "truth_${n}_s$sd" --threads 1 --no-plots > "truth_${n}_s$sd.log" 2>&1 ||
      { cat "truth_${n}_s$sd.log"; fail "the truth run $n (seed $sd) failed"; }
  done
}
truth cap "${cap[@]}" & t1=$!
truth cap800 "${cap[@]}" --set sources.0.count=800 & t2=$!
wait_ok $t1 $t2
truth ctl --set pairs.0.rolling_friction=0.5 & t1=$!
truth ctl800 --set pairs.0.rolling_friction=0.5 --set sources.0.count=800 & t2=$!
wait_ok $t1 $t2

dataset() {  # folder, truth folder, extra override
  mkdir -p "$1"
  python3 - "$2" "$1" "$3" "${truth_seeds[@]}" <<'PY'
import json, sys
# The measurement: the mean over the specimens (the truth seeds), as a lab averages its heaps
ms = [json.load(open(f"{sys.argv[1]}_s{sd}/summary.json"))["metrics"] for sd in sys.argv[4:]]
m = {k: sum(x[k] for x in ms) / len(ms) for k in ms[0] if all(isinstance(x.get(k), (int, float)) for x in ms)}
unc = {"repose_deg": (0.5, "deg"), "repose_surface_deg": (0.6, "deg"), "repose_height_m": (0.0008, "m"),
       "repose_base_radius_m": (0.0003, "m"), "mean_coordination": (0.25, "1")}
lines = ["source: made by tiledem run tests/inputs/repose_pour.yaml (" + sys.argv[1] + "; tools/loop/repose_capillary.sh)",
         "case: ../pour.yaml", "set: [" + sys.argv[3] + "]", "observables:"]
for k, (u, unit) in unc.items():
    lines.append(f"  - {{metric: {k}, value: {m[k]!r}, uncertainty: {u}, unit: '{unit}'}}")
open(sys.argv[2] + "/dataset.yaml", "w").write("\n".join(lines) + "\n")
PY
}
dataset cap truth_cap ""
dataset cap800 truth_cap800 "'sources.0.count=800'"
dataset ctl truth_ctl ""
dataset ctl800 truth_ctl800 "'sources.0.count=800'"

loop() {  # name
  run_loop "loop_$1" "$1" --held-out "${1}800" --params 'pairs.0.rolling_friction=[0.05,1.5]' \
    --candidates "$repo/tests/inputs/repose_candidates.yaml" --budget 5 --budget-after 8 --try 2 --max-effects 1 --seeds "${CLI_LOOP_SEEDS:-1,2,3}" --jobs 2
  grep -E "^(residual|loop):|cosine|after its fit" "loop_$1.log" || true
}
loop cap
loop ctl
python3 - loop_cap/loop.json loop_ctl/loop.json <<'PY'
import json, sys
h, c = (json.load(open(p)) for p in sys.argv[1:3])
print("cap: ranking", [(r["name"], round(r["cosine"], 3)) for r in h["ranking"]])
print("cap: recalibrated", [(t["name"], round(t["chi2"], 2), round(t["BIC"], 2)) for t in h["recalibrated"]])
print("cap: after", h.get("parameters_after"), "; simulations", h["simulations"], "; control", c["simulations"])
assert h["residual_before"]["all fitted"]["verdict"] == "structured", h["residual_before"]
assert h["added"] == ["capillary"], "capillary not added: " + h["conclusion"]
ic = h["information_criteria"]
assert ic["after"]["BIC"] < ic["before"]["BIC"] and h["held_out"]["chi2_after"] < h["held_out"]["chi2_before"]
theta = h["parameters_after"]["pairs.*.contact_angle_deg"]["value"]
assert abs(theta - 80) < 6, theta
assert c["residual_before"]["all fitted"]["verdict"].startswith("random"), c["residual_before"]
assert c["added"] == [] and c["ranking"] == [], c["conclusion"]
PY
echo "repose_capillary: ok"
