// The second-choice slots: Hertz normal force and SJKR cohesion, and the refusal of a bad combination.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.h"

using namespace tiledem;
using namespace tiledem::test;

TEST_CASE("Hertz head-on impact lasts the Hertz contact time", "[contact][hertz]") {
  // Two equal spheres, no damping: t_c = 2.868 (m_eff^2 / (R_eff E*^2 v))^(1/5) (Johnson 1985,
  // eq. 11.24 integrated) and the relative speed is returned.
  const double r = 0.5e-3, rho = 2000, E = 1e8, nu = 0.25, v = 0.2;
  ContactLawConfig l = law();
  l.normal = NormalLaw::hertz;
  PairCoeffs c;
  c.e_star = 1.0 / (2 * (1 - nu * nu) / E);
  c.kt_over_kn = 2.0 / 7.0;
  c.mu = 0.5;
  Engine eng = make_engine(l, c, rho, 0.1e-3);
  eng.add_granule({-r - 1e-7, 0, 0}, r, 0);
  eng.add_granule({r + 1e-7, 0, 0}, r, 0);
  eng.particles().v[0] = {0.5 * v, 0, 0};
  eng.particles().v[1] = {-0.5 * v, 0, 0};
  const double meff = 0.5 * sphere_mass(r, rho), reff = 0.5 * r;
  const double tc = 2.868 * std::pow(meff * meff / (reff * c.e_star * c.e_star * v), 0.2);
  eng.set_time_step(tc / 2000);
  double t0 = -1, t1 = -1;
  for (int k = 0; k < 20000 && t1 < 0; ++k) {
    eng.step();
    bool touch = eng.contacts() > 0;
    if (touch && t0 < 0) t0 = eng.time();
    if (!touch && t0 >= 0) t1 = eng.time();
  }
  REQUIRE(t1 > 0);
  // 2.868 is given to 4 digits (1e-3); the contact start/end fall within a step (1/2000): 3e-3.
  CHECK(t1 - t0 == Approx(tc).epsilon(3e-3));
  const auto& p = eng.particles();
  CHECK(std::fabs(p.v[1].x - p.v[0].x) == Approx(v).epsilon(1e-4));  // undamped: energy returned
}

TEST_CASE("SJKR cohesion: a granule resting on a plane sinks to the cohesive equilibrium", "[contact][cohesion]") {
  // Equilibrium of a sphere on a plane under gravity with the cohesive pull k_c A,
  // A = pi (2 r delta - delta^2): k_n delta - k_c pi (2 r delta - delta^2) = m g.
  const double r = 0.5e-3, rho = 2000, kn = 1e3, kc = 2e5, g = 9.81;
  ContactLawConfig l = law();
  l.cohesion = CohesionLaw::sjkr;
  PairCoeffs c = linear_pair(kn, 0.5, 0.5);
  c.kc = kc;
  Engine eng = make_engine(l, c, rho, 0.1e-3, {0, 0, -g});
  auto floor = std::make_unique<PlaneWall>(Vec3{0, 0, 0}, Vec3{0, 0, 1});
  floor->set_material(1);
  eng.add_wall(std::move(floor));
  eng.add_granule({0, 0, r}, r, 0);
  const double m = sphere_mass(r, rho);
  eng.set_time_step(M_PI * std::sqrt(m / kn) / 50);
  eng.run(20000);
  // Solve the quadratic k_c pi d^2 + (k_n - 2 pi k_c r) d - m g = 0 for the positive root
  const double a = kc * M_PI, b = kn - 2 * M_PI * kc * r, cc = -m * g;
  const double delta = (-b + std::sqrt(b * b - 4 * a * cc)) / (2 * a);
  const double without = m * g / kn;
  REQUIRE(delta > 1.5 * without);  // cohesion matters here
  // Static equilibrium after 400 damped contact times: 1e-6 relative.
  CHECK(r - eng.particles().x[0].z == Approx(delta).epsilon(1e-6));
}

TEST_CASE("a bad slot combination is refused at start-up with the reason", "[contact]") {
  ContactLawConfig l = law(RollingLaw::epsd, TangentialLaw::none);
  CHECK_THROWS_WITH(ContactModel::validate(l), Catch::Contains("rolling resistance needs a tangential model"));
}

TEST_CASE("a history vector whose square underflows is forgotten, not turned into NaN", "[contact][friction]") {
  // rotate_into_plane divides (v.n)^2 by |v|^2: both underflow to 0 for |v| < 1e-154, and 0/0 made a
  // granule NaN in a shear cell of frictionless granules and walls (a rolling spring capped at a
  // vanishing normal force). Such a vector has no direction to keep: it becomes zero.
  const Vec3 n{0, 0, 1};
  Vec3 tiny{1e-170, 0, 1e-170};
  rotate_into_plane(tiny, n);
  CHECK(std::isfinite(tiny.x));
  CHECK(std::isfinite(tiny.z));
  CHECK(norm(tiny) == 0.0);
  // An ordinary vector keeps its length and loses its normal part (the usual case, unchanged)
  Vec3 v{3e-6, 0, 4e-6};
  rotate_into_plane(v, n);
  CHECK(v.z == Approx(0).margin(1e-20));
  CHECK(norm(v) == Approx(5e-6).epsilon(1e-12));
}
