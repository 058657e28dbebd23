// The scale law (coarse-graining) as a transform of a case: CaseConfig (real granules) -> CaseConfig
// (the simulated, alpha times larger granules), applied by the case loader to every case, whatever
// it runs (case_file.h). `scale: {coarse_grain: alpha}` in the case file, or `--set scale.coarse_grain=2`.
//
// The law. The geometry (walls, die, insertion boxes, domain) and the bulk density stay as they are;
// only the granules are alpha times larger, so a bed of the same depth carries the same stress
// sigma ~ rho_bulk g H. A contact then carries F ~ sigma d^2, i.e. alpha^2 times the real force. Every
// contact law below is scaled so that at the same relative overlap delta / d it gives alpha^2 times
// the real force: then the relative overlaps, the packing, the coordination number and the stress-
// strain response of the bed are those of the real powder (the contact forces of the bed are a
// stress field, and the stress is what is measured).
//   - diameters (the sieve sizes):           d_sim = alpha d
//   - linear normal stiffness:              k_sim = alpha k        (F = k delta: alpha * alpha)
//     (tangential and rolling springs follow: k_t = kt_over_kn k_n; EPSD k_r = 2.25 k_n mu_r^2 R^2)
//   - explicit viscous damping damping_Ns_m: eta_sim = alpha^2 eta (eta = 2 zeta sqrt(m_eff k) with
//     m ~ alpha^3 and k ~ alpha keeps the damping ratio zeta, hence the restitution; a `restitution`
//     is dimensionless and kept)
//   - Hertz: Young's modulus and Poisson's ratio unchanged (F = 4/3 E* sqrt(R) delta^(3/2) gives
//     F / R^2 = 4/3 E* (delta / R)^(3/2): alpha^2 at the same relative overlap; its tangent stiffness
//     2 E* sqrt(R delta) grows as alpha, as the linear law's)
//   - SJKR cohesion energy density k_c unchanged (F = k_c A with the overlap area A ~ R delta ~ alpha^2
//     at the same relative overlap; the pull-off force scales as d^2, as Thakur et al. found)
//   - capillary bridge: surface tension x alpha, liquid volume x alpha^3 (Willett's force
//     2 pi R gamma cos(theta) / (1 + 2.1 s^ + 10 s^^2), s^ = s/2 sqrt(R / V), is then alpha^2 at the same
//     relative gap s / d, and the rupture distance (1 + theta/2) V^(1/3) is alpha times the real one: the
//     adhesive force grows with d^2 as Thakur et al. require; the contact angle is kept)
//   - friction, rolling friction, rolling damping ratio, restitution, kt_over_kn: dimensionless, kept
//   - drag by the interstitial air (`air`, src/engine/fluid.h): a simulated granule of diameter alpha d
//     stands for alpha^3 real granules of diameter d, so its drag is alpha^3 times the drag on one real
//     granule at the same slip, F = alpha^3 C 3 pi mu d (u - v) f(Re_d), Re_d = rho_f |u - v| d / mu
//     with d = d_sim / alpha (the transform sets air.coarse_grain = alpha, from which the engine takes
//     d): the parcel then falls at the real granule's terminal velocity with its response time
//     rho_p d^2 / (18 mu) (the CFD-DEM parcel rule: Bierwisch et al. 2009, Radl et al. 2011 below).
//     Buoyancy rho_f V_sim g is alpha^3 a real granule's by itself; the gas's properties are kept
//   - granule counts: count / alpha^3 (rounded, at least 1), so that the mass is kept; a `mass_kg` is kept
//   - a settle stage's ke_per_granule_J: x alpha^3 (a simulated granule is alpha^3 real ones; the same
//     kinetic energy per unit mass, i.e. the same speed)
//   - the Verlet skin and the mesh voxel size, when left to their defaults, are derived from the
//     simulated granules as before; explicit `skin_m`, `voxel_m` and `dt_s` are simulation settings and
//     are not scaled (the contact time grows as alpha, t_c ~ sqrt(m / k), so an explicit dt stays stable).
// Sources: the linear stiffness growing with the granule size and the adhesive force with its square,
// for a scale-independent bulk response in confined and unconfined compression: Thakur, Ooi & Ahmadian
// (2016), "Scaling of discrete element model parameters for cohesionless and cohesive solid", Powder
// Technol. 293, 130-137. Coarse-grained DEM of powder cavity (die) filling: Bierwisch, Kraft, Riedel &
// Moseler (2009), J. Mech. Phys. Solids 57, 10-31. A scaling law for the linear spring-dashpot model of
// parcels in dynamic (collisional) gas-particle flow: Radl, Radeke, Khinast & Sundaresan (2011), 8th Int.
// Conf. CFD in Oil & Gas, Metallurgical and Process Industries, Trondheim, paper CFD11-124. The paper
// this project follows (Sect. 5.1.3) used "a series of scale laws that kept the properties of the
// simulated bed constant despite using fewer granules" (its ref. 19) without stating them.
// What is not invariant: times. The contact time grows as alpha and the rattling of single granules
// under gravity (a granule on a plate: F = m g ~ alpha^3 against k ~ alpha, delta / d ~ alpha) is not
// a bed property; quantities set by the number of granules across a gap (an outlet a few granules
// wide, a thin layer) are not kept either.
#pragma once
#include <map>
#include <string>

#include "case_config.h"

namespace tiledem {

// The simulated case for the real-granule case `real` and its coarse_grain alpha (>= 1; 1 changes
// nothing but marks it scaled). The result has `scaled` set. Throws std::invalid_argument when `real`
// is already scaled (the transform must be applied once) or alpha is not a finite number >= 1.
CaseConfig apply_scale(const CaseConfig& real);

// The scale metrics of a (scaled) case for summary.json: `coarse_grain`, and per pair the simulated
// normal stiffness `kn_sim_N_m.<a>-<b>` (N/m) and, when the damping is explicit, `damping_sim_Ns_m.<a>-<b>`.
void add_scale_metrics(const CaseConfig& cfg, std::map<std::string, double>& metrics);

}  // namespace tiledem
