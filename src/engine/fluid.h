// Drag and buoyancy of the interstitial gas on every granule: a body force applied with gravity in the
// integrator's force step (not a contact slot). The gas is quiescent or moves uniformly at u; the
// granules do not act on it (one-way coupling). SI units; the case-file keys are under `air`
// (docs/case-file.md; the model: docs/extending.md, "A body force: drag by interstitial air").
//
// Drag on a sphere of diameter d moving at v through gas of viscosity mu and density rho_f:
//   F = C 3 pi mu d (u - v) f(Re),   Re = rho_f |u - v| d / mu,
//   stokes:            f = 1                                  (Stokes 1851, Trans. Camb. Phil. Soc. 9, 8)
//   schiller_naumann:  f = 1 + 0.15 Re^0.687 for Re < 1000    (Schiller & Naumann 1933, Z. Ver. Dtsch.
//                      Ing. 77, 318), i.e. C_D = 24/Re (1 + 0.15 Re^0.687); above Re = 1000 Newton's
//                      C_D = 0.44, f = 0.44 Re / 24 (the standard drag curve, Clift, Grace & Weber 1978,
//                      Bubbles, Drops, and Particles, Academic Press, ch. 5; the two meet within 0.4 %)
// C (`drag_correction`, dimensionless, 1 for an isolated sphere) stands for what the single-sphere
// law leaves out: a non-spherical shape, and the voidage of a dense stream. The latter is not computed:
// Di Felice 1994 (Int. J. Multiphase Flow 20, 153) multiplies the single-sphere drag by eps^(-chi),
// chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2), eps the local voidage (about 2.3 at eps = 0.8, 13 at 0.5):
// without it, drag in a dense stream is underestimated by that factor (less the part of it the
// entrained gas, moving with the stream, takes back: it is not modelled either).
// Buoyancy: F_b = -rho_f V g (Archimedes; exact in a gas at rest or in uniform motion, whose pressure
// is hydrostatic). No fluid torque on the granules.
//
// Coarse-graining (src/app/scale.h): a simulated granule of diameter alpha d stands for alpha^3 real
// granules of diameter d, so its drag is alpha^3 times the drag on one real granule at the same slip
// (d = d_sim / alpha in F and in Re): the CFD-DEM parcel rule (Bierwisch, Kraft, Riedel & Moseler 2009,
// J. Mech. Phys. Solids 57, 10; Radl, Radeke, Khinast & Sundaresan 2011, CFD11-124). A parcel of
// alpha^3 times the mass then falls at the real granule's terminal velocity and relaxes with its
// response time tau_p = rho_p d^2 / (18 mu). Buoyancy on the parcel's own volume is alpha^3 times a
// real granule's, as it must be.
//
// Time integration: the force of step n+1 is evaluated at the half-step velocity v(n+1/2) (the
// velocity-Verlet drift's velocity, as the engine's background damping and contact dashpots are), so
// the half-step velocities follow the explicit Euler map v <- v + dt (g' + (u - v) f / tau_p): the
// terminal velocity is exact, the transient's relative error is first order, dt / (2 tau_eff), with
// tau_eff = tau_p / (C (f + Re f')) the response time to a small change of slip (Schiller-Naumann:
// f + Re f' = 1 + 0.253 Re^0.687, 4.7 at Re = 50, 30 at Re = 1000), and the scheme is stable for
// dt < 2 tau_eff. The runner refuses a time step above tau_p / (200 C) of the smallest real granule of
// the lowest density: stable up to Re = 1000, the transient within 0.25 % (Stokes), 1.2 % (Re = 50),
// 7.5 % (Re = 1000). For the granules of a press fill (>= 0.1 mm, tau_p >= 0.05 s) against dt ~ 1e-6 s
// it is never near.
#pragma once
#include <string>
#include <vector>

#include "vec3.h"

namespace tiledem {

enum class DragLaw { none, stokes, schiller_naumann };

// The case-file names of the drag laws, in enum order (`air.drag`).
inline const std::vector<std::string>& drag_law_names() {
  static const std::vector<std::string> names = {"none", "stokes", "schiller_naumann"};
  return names;
}

// The gas around the granules (case-file map `air`). drag none: vacuum (no drag, no buoyancy).
struct AirConfig {
  DragLaw drag = DragLaw::none;          // drag: the law (none | stokes | schiller_naumann)
  double viscosity_pa_s = 1.81e-5;       // viscosity_Pa_s: dynamic viscosity mu, Pa s (air at 20 C)
  double density_kg_m3 = 1.20;           // density_kg_m3: gas density rho_f, kg/m^3 (air at 20 C)
  Vec3 velocity_m_s;                     // velocity_m_s: the gas velocity u (uniform), m/s
  double drag_correction = 1.0;          // drag_correction: C, multiplies the drag (dimensionless)
  // Simulated / real granule diameter alpha (set by the scale transform, not a case key): the drag on
  // a granule of radius r is alpha^3 times that on a real granule of radius r / alpha.
  double coarse_grain = 1.0;
};

// f(Re) = F / (3 pi mu d |u - v|) of the law (dimensionless).
double drag_factor(DragLaw law, double re);

// The force of the gas (drag + buoyancy) on a (simulated) granule, N, with its constants taken once.
class AirForce {
 public:
  AirForce(const AirConfig& a, const Vec3& gravity);

  bool on() const { return law_ != DragLaw::none; }

  // Radius r (m, simulated), velocity v (m/s): drag + buoyancy, N.
  Vec3 operator()(double r, const Vec3& v) const;

  // Stokes response time tau_p / C = rho_p d^2 / (18 mu C) of a real granule of density rho_p (kg/m^3)
  // behind a simulated one of radius r (m), s: the same for the parcel (mass and drag both x alpha^3).
  double response_time(double rho_p, double r) const;

 private:
  DragLaw law_;
  Vec3 u_;
  double mu_, re_per_d_slip_, inv_alpha_, correction_, stokes_per_r_;
  Vec3 buoyancy_per_volume_;
};

}  // namespace tiledem
