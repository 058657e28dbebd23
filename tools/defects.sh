#!/usr/bin/env bash
# Defect injection: does the test suite catch small, plausible bugs in the engine?
#
# Copies the working tree (tracked and untracked, not ignored files) to a temporary directory, builds
# it once, then for each defect below replaces one exact source line, rebuilds, runs the test
# binaries named for it and restores the line. Prints a table defect -> caught / not caught and exits
# non-zero if any defect is not caught (or a patch no longer applies: each line must occur exactly
# once, so a defect that silently stops applying fails loudly instead).
#
# Long (one rebuild of the engine and a test run per defect, minutes each on two cores): run it niced,
#   nice -n 10 tools/defects.sh [--keep] [--jobs N]
# Not part of ctest. --keep leaves the temporary tree (its path is printed).
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
keep=0
jobs=2
while [ $# -gt 0 ]; do
  case "$1" in
    --keep) keep=1 ;;
    --jobs) jobs="$2"; shift ;;
    *) echo "usage: $0 [--keep] [--jobs N]" >&2; exit 2 ;;
  esac
  shift
done

# Defects: name | file | the exact line (leading spaces included) | its replacement | test binaries
# (space separated; each run with the filter "~[slow]").
defects=(
  "tangential spring not rotated into the tangent plane|src/engine/contact_model.h|    rotate_into_plane(xi, in.n);|    (void)0;|test_engine"
  "wall angular velocity left out of the granule-wall rolling spin|src/engine/engine.cpp|        in.wrel = p_.w[i] - walls_[w]->state().angular_velocity;|        in.wrel = p_.w[i];|test_engine"
  "EPSD rolling stiffness 9x too small|src/engine/contact_model.h|    double kr = 2.25 * k * c.mu_r * c.mu_r * in.r_eff * in.r_eff;|    double kr = 0.25 * k * c.mu_r * c.mu_r * in.r_eff * in.r_eff;|test_engine"
  "contact history dropped at every list rebuild|src/engine/neighbor.cpp|  if (carry) carry_history(inv, H);|  (void)carry;|test_engine"
  "normal damping sign flipped|src/engine/contact_model.h|    return -eta * vn;|    return eta * vn;|test_engine"
  "Coulomb cap removed|src/engine/contact_model.h|    if (ft2 > fmax * fmax) {|    if (false) {|test_engine"
  "tangential force torque with the wrong sign|src/engine/contact_model.h|    out.torque_i = -in.r_i * nxft + mr;|    out.torque_i = in.r_i * nxft + mr;|test_engine"
  "partner granule gets half the reaction force|src/engine/engine.cpp|          fj -= out.force;|          fj -= 0.5 * out.force;|test_engine"
  "Hertz tangent stiffness halved|src/engine/contact_model.h|    k = kd = 2.0 * c.e_star * a;|    k = kd = c.e_star * a;|test_engine"
  "hysteretic spring unloads along k1|src/engine/contact_model.h|      const double k2 = c.k2_over_k1 * k1;|      const double k2 = k1;|test_engine"
  "hysteretic delta_max read with the pair's sign|src/engine/contact_model.h|    const double k1 = c.kn, dmax = std::fabs(h[0]);|    const double k1 = c.kn, dmax = h[0];|test_engine"
  "hysteretic time step from k1|src/engine/contact_model.cpp|    if (law_.normal == NormalLaw::hysteretic) k_normal = c.k2_over_k1 * c.kn;  // unloading: the stiffer|    (void)0;|test_engine"
  "air drag on a parcel without the alpha^3 of its real granules|src/engine/fluid.cpp|      stokes_per_r_(a.drag_correction * 3.0 * M_PI * a.viscosity_pa_s * 2.0 * a.coarse_grain * a.coarse_grain),|      stokes_per_r_(a.drag_correction * 3.0 * M_PI * a.viscosity_pa_s * 2.0 / a.coarse_grain),|test_engine"
  "Schiller-Naumann exponent 0.697|src/engine/fluid.cpp|  if (re < 1000.0) return 1.0 + 0.15 * std::pow(re, 0.687);  // Schiller & Naumann 1933|  if (re < 1000.0) return 1.0 + 0.15 * std::pow(re, 0.697);|test_engine"
  "buoyancy along gravity|src/engine/fluid.cpp|      buoyancy_per_volume_(-a.density_kg_m3 * gravity) {}|      buoyancy_per_volume_(a.density_kg_m3 * gravity) {}|test_engine"
)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/tiledem-defects.XXXXXX")
cleanup() { if [ "$keep" = 0 ]; then rm -rf "$tmp"; else echo "kept $tmp"; fi; }
trap cleanup EXIT
echo "copying the tree to $tmp"
(cd "$here" && git ls-files -co --exclude-standard -z | xargs -0 cp --parents -t "$tmp")

export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$tmp}
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$tmp" -B "$tmp/build" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" >/dev/null

# Every binary any defect names, built once on the intact tree: a test that fails there would be
# counted as "caught" for every defect, so the intact run must pass.
all_bins=$(printf '%s\n' "${defects[@]}" | awk -F'|' '{print $5}' | tr ' ' '\n' | sort -u)
echo "building and running the intact tree"
for b in $all_bins; do
  cmake --build "$tmp/build" -j"$jobs" --target "$b" >"$tmp/build-intact.log" 2>&1 ||
    { tail -30 "$tmp/build-intact.log"; echo "the intact tree does not build" >&2; exit 1; }
  "$tmp/build/tests/$b" "~[slow]" >"$tmp/run-intact-$b.log" 2>&1 ||
    { tail -30 "$tmp/run-intact-$b.log"; echo "the intact tree fails $b: fix that first" >&2; exit 1; }
done

# Replace the one line of $2 that is exactly $3 by $4; fails unless it occurs exactly once.
patch_line() {
  python3 - "$@" <<'EOF'
import sys
path, old, new = sys.argv[1:4]
lines = open(path).read().split("\n")
hits = [i for i, l in enumerate(lines) if l == old]
if len(hits) != 1:
    sys.exit(f"{path}: the line {old.strip()!r} occurs {len(hits)} times, expected exactly once")
lines[hits[0]] = new
open(path, "w").write("\n".join(lines))
EOF
}

results=()
missed=0
for d in "${defects[@]}"; do
  IFS='|' read -r name file old new bins <<<"$d"
  echo "defect: $name"
  cp "$tmp/$file" "$tmp/$file.orig"
  if ! patch_line "$tmp/$file" "$old" "$new"; then
    results+=("$name|patch does not apply")
    missed=1
    mv "$tmp/$file.orig" "$tmp/$file"
    continue
  fi
  verdict="not caught"
  for b in $bins; do
    if ! cmake --build "$tmp/build" -j"$jobs" --target "$b" >"$tmp/build-defect.log" 2>&1; then
      verdict="does not build"
      break
    fi
    if ! "$tmp/build/tests/$b" "~[slow]" >"$tmp/run-defect.log" 2>&1; then
      failed=$(grep -B1 -h "^with expansion\|FAILED" "$tmp/run-defect.log" | grep -o "test_[a-z_]*\.cpp" | sort -u | tr '\n' ' ')
      verdict="caught (${b}: ${failed% })"
      break
    fi
  done
  case "$verdict" in caught*) ;; *) missed=1 ;; esac
  results+=("$name|$verdict")
  echo "  -> $verdict"
  mv "$tmp/$file.orig" "$tmp/$file"
done

echo
printf '%-66s %s\n' "defect" "result"
printf '%-66s %s\n' "------" "------"
for r in "${results[@]}"; do
  printf '%-66s %s\n' "${r%%|*}" "${r#*|}"
done
exit "$missed"
