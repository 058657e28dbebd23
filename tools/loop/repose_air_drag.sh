#!/bin/bash
# `tiledem loop` on data with air drag hidden: a heap of fine granules poured through air.
# Truth: tiledem itself, tests/inputs/repose_pour.yaml run as a fine powder: real granules of
# 0.10-0.15 mm coarse-grained x16 (`scale.coarse_grain=16`, the sieve, the count x4096, k_n / 16 and the
# settle criterion / 4096 as real-granule values, so that the simulation is the pour's 500 simulated
# granules of 1.6-2.4 mm at its 500 N/m), with the interstitial air switched on (Schiller-Naumann, air at
# 20 C, drag_correction C = 2 hidden). Each parcel is dragged as 4096 real granules (src/app/scale.h): a
# real 0.125 mm granule falls at 0.55 m/s terminal, so the air slows the stream (0.8 m/s at impact
# without it) and the flow down the heap. Two runs first (seeds 7, 8, 9, C = 1): without air the angle
# is 21.1 +- 0.24 deg (mean +- sd of three specimens), with it 27.2 +- 0.75 deg; height 7.8 +- 0.45 ->
# 9.3 +- 0.13 mm, base radius 22.5 +- 0.11 -> 20.4 +- 0.20 mm, coordination 2.82 +- 0.14 -> 3.14 +- 0.09:
# each far outside the specimen scatter. Datasets, uncertainties and the declared model (mu_r alone over
# [0.05, 1.5]) as tools/loop/repose_capillary.sh: five heap metrics, a measurement the mean of three
# specimens (truth seeds 11-13), every model value the mean of three others (--seeds 1,2,3). Fitted:
# the pours of 500 and 800 simulated granules; held out: 300. (With the 500-granule pour alone fitted
# and 800 held out, mu_r = 1.44 +- 0.02 took the drag's place: the residual came out random, chi^2 12.4
# for 4 dof, p = 0.014, while the held-out heap gave chi^2 171 for 5 channels: docs/loop.md.)
# Candidates: tests/inputs/repose_fine_candidates.yaml (air_drag, SJKR cohesion, the hysteretic contact).
#  - drag: the residual must be structured and air_drag added (BIC and the held-out chi^2 fall), its
#    fitted C within a factor 2 of the truth's 2 (a log-scale parameter: the check is on log C);
#  - ctl: the declared model itself (mu_r 0.5, no air): random within the uncertainty, nothing added.
# Not in the suite (minutes of CPU; docs/loop.md, "Air drag hidden in a fine-powder heap").
# Measured 2026-12-22 (docs/loop.md): structured (chi^2 36.4 / 9 dof at mu_r 0.75), air_drag traced at
# cosine 0.856 (the others 0.06, -0.03), added with C = 2.16 +- 0.66 and mu_r 0.20 +- 0.03 (truth 0.19),
# BIC 38.7 -> 7.3, held-out chi^2 1304 -> 2.6; control random (chi^2 2.8 / 9), nothing added.
# Usage: tools/loop/repose_air_drag.sh build/src/tiledem .   (about 13 minutes on 2 shared cores)
# CLI_LOOP_KEEP=DIR: work in DIR and keep it (to read the reports)
source "$(dirname "$0")/../../tests/scripts/lib/loop_setup.sh" || { echo "FAIL: cannot read the loop scripts' setup (run this script from its place in the repository)" >&2; exit 2; }

cp "$repo/tests/inputs/repose_pour.yaml" pour.yaml
fine=(--set scale.coarse_grain=16 --set 'sieve.sizes_m=[0.0001,0.00015]' --set 'pairs.*.kn_N_m=31.25'
      --set stages.1.ke_per_granule_J=2.44140625e-14)
air=(--set air.drag=schiller_naumann --set air.drag_correction=2)
n500=2048000  # 500 simulated granules x 16^3
n800=3276800
n300=1228800
truth_seeds=(${CLI_LOOP_TRUTH_SEEDS:-11 12 13})
truth() {  # name, --set ...: one specimen per truth seed
  local n=$1; shift
  for sd in "${truth_seeds[@]}"; do
    "$tiledem" run pour.yaml "${fine[@]}" "$@" --set seed=$sd --out "truth_${n}_s$sd" --threads 1 --no-plots > "truth_${n}_s$sd.log" 2>&1 ||
      { cat "truth_${n}_s$sd.log"; fail "the truth run $n (seed $sd) failed"; }
  done
}
truth drag "${air[@]}" --set sources.0.count=$n500 & t1=$!
truth drag800 "${air[@]}" --set sources.0.count=$n800 & t2=$!
wait_ok $t1 $t2
truth drag300 "${air[@]}" --set sources.0.count=$n300 & t1=$!
truth ctl300 --set pairs.0.rolling_friction=0.5 --set sources.0.count=$n300 & t2=$!
wait_ok $t1 $t2
truth ctl --set pairs.0.rolling_friction=0.5 --set sources.0.count=$n500 & t1=$!
truth ctl800 --set pairs.0.rolling_friction=0.5 --set sources.0.count=$n800 & t2=$!
wait_ok $t1 $t2

dataset() {  # folder, truth folder, count
  mkdir -p "$1"
  python3 - "$2" "$1" "$3" "${truth_seeds[@]}" <<'PY'
import json, sys
ms = [json.load(open(f"{sys.argv[1]}_s{sd}/summary.json"))["metrics"] for sd in sys.argv[4:]]
m = {k: sum(x[k] for x in ms) / len(ms) for k in ms[0] if all(isinstance(x.get(k), (int, float)) for x in ms)}
unc = {"repose_deg": (0.5, "deg"), "repose_surface_deg": (0.6, "deg"), "repose_height_m": (0.0008, "m"),
       "repose_base_radius_m": (0.0003, "m"), "mean_coordination": (0.25, "1")}
sets = ["'scale.coarse_grain=16'", "'sieve.sizes_m=[0.0001,0.00015]'", "'pairs.*.kn_N_m=31.25'",
        "'stages.1.ke_per_granule_J=2.44140625e-14'", f"'sources.0.count={sys.argv[3]}'"]
lines = ["source: made by tiledem run tests/inputs/repose_pour.yaml as a fine powder (" + sys.argv[1] +
         "; tools/loop/repose_air_drag.sh)", "case: ../pour.yaml", "set: [" + ", ".join(sets) + "]", "observables:"]
for k, (u, unit) in unc.items():
    lines.append(f"  - {{metric: {k}, value: {m[k]!r}, uncertainty: {u}, unit: '{unit}'}}")
open(sys.argv[2] + "/dataset.yaml", "w").write("\n".join(lines) + "\n")
PY
}
dataset drag truth_drag $n500
dataset drag800 truth_drag800 $n800
dataset drag300 truth_drag300 $n300
dataset ctl truth_ctl $n500
dataset ctl800 truth_ctl800 $n800
dataset ctl300 truth_ctl300 $n300

loop() {  # name
  run_loop "loop_$1" "$1" "${1}800" --held-out "${1}300" --params 'pairs.0.rolling_friction=[0.05,1.5]' \
    --candidates "$repo/tests/inputs/repose_fine_candidates.yaml" --budget 5 --budget-after 8 --try 2 --seeds "${CLI_LOOP_SEEDS:-1,2,3}" --jobs 2
  grep -E "^(residual|loop):|cosine|after its fit" "loop_$1.log" || true
}
loop drag
loop ctl
python3 - loop_drag/loop.json loop_ctl/loop.json <<'PY'
import json, math, sys
h, c = (json.load(open(p)) for p in sys.argv[1:3])
print("drag: before", h["residual_before"]["all fitted"], h["parameters_before"], "; held out", h["held_out"])
print("drag: ranking", [(r["name"], round(r["cosine"], 3)) for r in h["ranking"]])
print("drag: recalibrated", [(t["name"], round(t["chi2"], 2), round(t["BIC"], 2)) for t in h["recalibrated"]])
ic = h["information_criteria"]
print("drag: information criteria", ic)
print("drag: after", h.get("parameters_after"), "; simulations", h["simulations"], "; control", c["simulations"])
print("ctl:", c["residual_before"]["all fitted"], c["parameters_before"], "; held out", c["held_out"])
assert h["residual_before"]["all fitted"]["verdict"] == "structured", h["residual_before"]
assert h["added"] == ["air_drag"], "air_drag not added: " + h["conclusion"]
assert ic["after"]["BIC"] < ic["before"]["BIC"] and h["held_out"]["chi2_after"] < h["held_out"]["chi2_before"]
C = h["parameters_after"]["air.drag_correction"]["value"]
assert abs(math.log(C / 2)) < math.log(2), C
assert c["residual_before"]["all fitted"]["verdict"].startswith("random"), c["residual_before"]
assert c["added"] == [] and c["ranking"] == [], c["conclusion"]
PY
echo "repose_air_drag: ok"
