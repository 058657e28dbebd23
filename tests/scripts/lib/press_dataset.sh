# Sourced by the compression loop scripts (tests/scripts/cli_loop.sh, tools/loop/press_two_effects.sh)
# after loop_setup.sh, with $four (the cycles override) and $truth_seeds set; $dataset_source names the
# script in each dataset's `source`.
# A dataset from a truth run: per cycle the two moduli and the irreversible strain, seeded noise
dataset() {  # folder, truth folder, extra override, seed
  mkdir -p "$1"
  python3 - "$2" "$1" "$4" "${truth_seeds[@]}" <<'PY'
import csv, random, sys
# The measurement: per cycle the mean over the specimens (the truth seeds), as a lab averages its tests
runs = [list(csv.DictReader(open(f"{sys.argv[1]}_s{sd}/compression_cycles.csv"))) for sd in sys.argv[4:]]
assert len({len(r) for r in runs}) == 1, "the truth specimens ran different numbers of cycles"
rows = [{k: (v if k == "cycle" else sum(float(r[i][k]) for r in runs) / len(runs)) for k, v in runs[0][i].items()}
        for i in range(len(runs[0]))]
rng = random.Random(int(sys.argv[3]))
# (column, noise, uncertainty): the noise added to each value, and the stated standard uncertainty of
# the measurement = the noise and the scatter of a mean of three specimens combined (the model's own
# scatter is the loop's: it measures it from its replicates). One specimen's sd over six seeds (11-13,
# 21-23; relative, per cycle): moduli 3-12 %, irreversible strain 6-63 %; a mean of three: up to 7 % and
# 36 %; with the noise (5 %, 25 %): 7 % (moduli) and 45 % (irreversible strain)
for col, noise, unc in (("modulus_loading_Pa", 0.05, 0.07), ("modulus_unloading_Pa", 0.05, 0.07),
                        ("irreversible_strain", 0.25, 0.45)):
    with open(f"{sys.argv[2]}/{col}.csv", "w") as f:
        f.write(f"cycle,{col},uncertainty\n")
        for r in rows:
            v = float(r[col])
            f.write(f"{r['cycle']},{v * (1 + noise * rng.gauss(0, 1))!r},{unc * v!r}\n")
PY
  cat > "$1/dataset.yaml" <<YAML
source: made by tiledem run tests/inputs/small_press.yaml ($2; ${dataset_source}), noise 5 % (moduli), 25 % (irreversible strain)
case: ../press.yaml
set: ['$four'$3]
observables:
  - {curve: {file: compression_cycles.csv, x: cycle, y: modulus_loading_Pa, points: modulus_loading_Pa.csv}, unit: Pa, branch: loading}
  - {curve: {file: compression_cycles.csv, x: cycle, y: modulus_unloading_Pa, points: modulus_unloading_Pa.csv}, unit: Pa, branch: unloading}
  - {curve: {file: compression_cycles.csv, x: cycle, y: irreversible_strain, points: irreversible_strain.csv}, unit: '1'}
YAML
}
