// Drag and buoyancy of the gas (the model and its sources: fluid.h).
#include "fluid.h"

#include <cmath>

namespace tiledem {

double drag_factor(DragLaw law, double re) {
  if (law == DragLaw::stokes) return 1.0;
  if (re < 1000.0) return 1.0 + 0.15 * std::pow(re, 0.687);  // Schiller & Naumann 1933
  return 0.44 / 24.0 * re;                                   // Newton's regime: C_D = 0.44
}

AirForce::AirForce(const AirConfig& a, const Vec3& gravity)
    : law_(a.drag),
      u_(a.velocity_m_s),
      mu_(a.viscosity_pa_s),
      re_per_d_slip_(a.density_kg_m3 / a.viscosity_pa_s),
      inv_alpha_(1.0 / a.coarse_grain),
      correction_(a.drag_correction),
      // alpha^3 real granules, each C 3 pi mu d f (u - v) with d = 2 r / alpha: C 3 pi mu 2 r alpha^2
      stokes_per_r_(a.drag_correction * 3.0 * M_PI * a.viscosity_pa_s * 2.0 * a.coarse_grain * a.coarse_grain),
      buoyancy_per_volume_(-a.density_kg_m3 * gravity) {}

Vec3 AirForce::operator()(double r, const Vec3& v) const {
  const Vec3 slip = u_ - v;
  double f = 1.0;
  if (law_ == DragLaw::schiller_naumann) f = drag_factor(law_, re_per_d_slip_ * norm(slip) * 2.0 * r * inv_alpha_);
  return (stokes_per_r_ * r * f) * slip + (4.0 / 3.0 * M_PI * r * r * r) * buoyancy_per_volume_;
}

double AirForce::response_time(double rho_p, double r) const {
  const double d = 2.0 * r * inv_alpha_;
  return rho_p * d * d / (18.0 * mu_ * correction_);
}

}  // namespace tiledem
