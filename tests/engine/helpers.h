// Small builders for engine tests.
#pragma once
#include <cmath>
#include <memory>

#include "engine.h"
#include "motion_profiles.h"

namespace tiledem::test {

// Pair coefficients of a linear spring-dashpot with restitution e (e = 1: no damping).
inline PairCoeffs linear_pair(double kn, double e, double mu, double kt_over_kn = 2.0 / 7.0, double mu_r = 0) {
  PairCoeffs c;
  c.kn = kn;
  c.kt_over_kn = kt_over_kn;
  if (e < 1) c.set_restitution(e);
  c.mu = mu;
  c.mu_r = mu_r;
  return c;
}

// An engine with granule material 0 and wall material 1 sharing the same pair coefficients.
inline Engine make_engine(const ContactLawConfig& law, const PairCoeffs& c, double density, double skin,
                          Vec3 gravity = {0, 0, 0}) {
  ContactModel m = ContactModel::single(law, c, density);
  int wall = m.add_material("wall", 0);
  m.set_pair(0, wall, c);
  EngineSettings s;
  s.skin = skin;
  s.gravity = gravity;
  return Engine(std::move(m), s);
}

inline ContactLawConfig law(RollingLaw r = RollingLaw::none, TangentialLaw t = TangentialLaw::spring_coulomb) {
  ContactLawConfig l;
  l.rolling = r;
  l.tangential = t;
  return l;
}

// Constant-velocity translation from a start pose: x(t) = x0 + u t.
class Translation : public MotionProfile {
 public:
  Translation(Vec3 x0, Vec3 u) : x0_(x0), u_(u) {}
  RigidState at(double t) const override {
    RigidState s;
    s.position = x0_ + u_ * t;
    s.velocity = u_;
    return s;
  }
  double max_speed() const override { return norm(u_); }

 private:
  Vec3 x0_, u_;
};

inline double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * M_PI * r * r * r; }

// Granules 0 and 1 (equal, radius r, m) head-on along x at surface gap `gap` (m), closing at speed v
// (m/s), with no spin and no force left from an earlier step; the list is rebuilt at the next step.
inline void place_head_on(Engine& eng, double r, double gap, double v) {
  auto& p = eng.particles();
  for (int i = 0; i < 2; ++i) p.w[i] = p.f[i] = p.t[i] = Vec3{};
  p.x[0] = {-r - 0.5 * gap, 0, 0};
  p.x[1] = {r + 0.5 * gap, 0, 0};
  p.v[0] = {0.5 * v, 0, 0};
  p.v[1] = {-0.5 * v, 0, 0};
  eng.invalidate();
}

}  // namespace tiledem::test
