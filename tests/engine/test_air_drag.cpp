// Drag and buoyancy of the interstitial gas (src/engine/fluid.h) on single granules against the
// analytic results: the Stokes transient from rest, v(t) = v_t (1 - exp(-t / tau_p)); the
// Schiller-Naumann terminal velocity (the root of the force balance, found here by bisection); a
// granule in a moving gas without gravity relaxing to the gas velocity; buoyancy in a dense fluid
// (a heavy granule sinking slower, a light one rising); a coarse-grained parcel (alpha = 4) falling at
// the real granule's terminal velocity with the real granule's response time; and the same bits for 1
// and 2 threads.
//
// The scheme's error (fluid.h): the force is taken at the half-step velocity, so the half-step
// velocities follow the explicit Euler map w <- w + dt (a - w / tau_p) (Stokes): its fixed point is the
// exact terminal velocity, and its transient decays as (1 - h)^k = exp(-k h (1 + h/2 + ...)), h =
// dt / tau_p, instead of exp(-k h): an error of v_t (h/2) (t/tau_p) exp(-t/tau_p) <= v_t h / (2e) in
// the transient (plus O(h^2)), first order in h. The tolerances below are v_t h / 2, above that bound
// and below what each defect the tests are meant to catch changes.
#include <catch2/catch.hpp>

#include <omp.h>

#include <cmath>
#include <random>

#include "helpers.h"

using namespace tiledem;
using namespace tiledem::test;

namespace {

constexpr double kG = 9.81;          // m/s^2
constexpr double kMuAir = 1.81e-5;   // Pa s, air at 20 C
constexpr double kRhoAir = 1.20;     // kg/m^3

AirConfig air(DragLaw law, double mu = kMuAir, double rho_f = kRhoAir, Vec3 u = {}, double alpha = 1) {
  AirConfig a;
  a.drag = law;
  a.viscosity_pa_s = mu;
  a.density_kg_m3 = rho_f;
  a.velocity_m_s = u;
  a.coarse_grain = alpha;
  return a;
}

// One free granule of diameter d (m, simulated) and density rho_p (kg/m^3) at the origin, at rest, in
// the gas `a`, under gravity g; no walls, a skin and a domain it never leaves.
Engine one_granule(double d, double rho_p, const AirConfig& a, Vec3 g, double dt) {
  ContactModel m = ContactModel::single(law(), linear_pair(1e3, 0.5, 0.5), rho_p);
  EngineSettings s;
  s.skin = 100;
  s.gravity = g;
  s.air = a;
  s.domain_lo = {-1e4, -1e4, -1e4};
  s.domain_hi = {1e4, 1e4, 1e4};
  Engine e(std::move(m), s);
  e.add_granule({0, 0, 0}, 0.5 * d, 0);
  e.set_time_step(dt, TimeStepInfo{});  // no contact: no stability limit of a spring
  return e;
}

// Terminal velocity (m/s, positive downwards) of a sphere of diameter d and density rho_p under
// Schiller-Naumann drag x C in gas (mu, rho_f): the root of m g (1 - rho_f / rho_p) = F_drag(v), by
// bisection (F_drag grows monotonically with v), written here from the formulas, not from fluid.h.
double schiller_naumann_terminal(double d, double rho_p, double mu, double rho_f, double C = 1) {
  const double weight = rho_p * M_PI / 6 * d * d * d * kG * (1 - rho_f / rho_p);
  double lo = 0, hi = 100;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi);
    const double re = rho_f * v * d / mu;
    const double drag = C * 3 * M_PI * mu * d * v * (1 + 0.15 * std::pow(re, 0.687));
    (drag > weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST_CASE("the gas's force on a granule at a given slip, for each law", "[air_drag]") {
  // A 1 mm granule in air at rest, moving down at v: drag up, buoyancy up (-rho_f V g, g down)
  const double d = 1e-3, r = 0.5 * d, V = M_PI / 6 * d * d * d;
  const Vec3 g{0, 0, -kG};
  const Vec3 buoyancy{0, 0, kRhoAir * V * kG};
  auto force = [&](DragLaw law, double v) { return AirForce(air(law), g)(r, Vec3{0, 0, -v}) - buoyancy; };
  // At rest: buoyancy alone (1e-15 relative: round-off)
  CHECK(norm(AirForce(air(DragLaw::stokes), g)(r, Vec3{}) - buoyancy) < 1e-15 * norm(buoyancy));
  // Stokes: 3 pi mu d v at any speed
  for (double v : {0.01, 1.0, 30.0}) CHECK(force(DragLaw::stokes, v).z == Approx(3 * M_PI * kMuAir * d * v).epsilon(1e-13));
  // Schiller-Naumann at Re = 25 (v = 25 mu / (rho_f d) = 0.377 m/s): C_D = 24/Re (1 + 0.15 Re^0.687), F = C_D
  // rho_f v^2 / 2 pi d^2 / 4
  const double v25 = 25 * kMuAir / (kRhoAir * d);
  const double cd25 = 24.0 / 25 * (1 + 0.15 * std::pow(25.0, 0.687));
  CHECK(force(DragLaw::schiller_naumann, v25).z == Approx(cd25 * 0.5 * kRhoAir * v25 * v25 * M_PI * d * d / 4).epsilon(1e-13));
  // Newton's regime, Re = 2000 (v = 30.2 m/s): C_D = 0.44
  const double v2000 = 2000 * kMuAir / (kRhoAir * d);
  CHECK(force(DragLaw::schiller_naumann, v2000).z == Approx(0.44 * 0.5 * kRhoAir * v2000 * v2000 * M_PI * d * d / 4).epsilon(1e-13));
  // The two branches meet at Re = 1000 within 0.4 %
  CHECK(drag_factor(DragLaw::schiller_naumann, 999.999) == Approx(drag_factor(DragLaw::schiller_naumann, 1000.0)).epsilon(4e-3));
  // The drag_correction C multiplies the drag, not the buoyancy
  AirConfig c = air(DragLaw::schiller_naumann);
  c.drag_correction = 2.5;
  CHECK((AirForce(c, g)(r, Vec3{0, 0, -v25}) - buoyancy).z == Approx(2.5 * force(DragLaw::schiller_naumann, v25).z).epsilon(1e-13));
}

TEST_CASE("a granule falling from rest in Stokes drag follows v_t (1 - exp(-t / tau_p))", "[air_drag]") {
  // 50 um, 1100 kg/m^3 in air: v_t = (rho_p - rho_f) g d^2 / (18 mu) = 0.0827 m/s (Re 0.27),
  // tau_p = rho_p d^2 / (18 mu) = 8.44 ms; dt = 2 us, h = dt / tau_p = 2.4e-4
  const double d = 50e-6, rho_p = 1100, dt = 2e-6;
  const double tau = rho_p * d * d / (18 * kMuAir);
  const double vt = (rho_p - kRhoAir) * kG * d * d / (18 * kMuAir);
  Engine e = one_granule(d, rho_p, air(DragLaw::stokes), {0, 0, -kG}, dt);
  // Tolerance v_t h / 2 = 1.0e-5 m/s (the first-order bound v_t h / (2e) = 3.6e-6 m/s, see the top);
  // buoyancy is 1.1e-3 v_t = 9e-5 m/s, so a missing or reversed buoyancy fails at late times
  const double tol = 0.5 * vt * dt / tau;
  double worst = 0;
  for (int k = 1; k <= 50; ++k) {
    e.run(static_cast<std::int64_t>(std::llround(0.1 * tau / dt)));
    const double t = e.time();
    const double expect = -vt * (1 - std::exp(-t / tau));
    INFO("t = " << t << " s");
    REQUIRE(e.particles().v[0].z == Approx(expect).margin(tol));
    worst = std::max(worst, std::fabs(e.particles().v[0].z - expect));
    CHECK(e.particles().v[0].x == 0);
    CHECK(e.particles().v[0].y == 0);
  }
  CHECK(e.time() > 4.9 * tau);
  WARN("worst |v - v_exact| = " << worst << " m/s, " << worst / vt << " of v_t");
}

TEST_CASE("a granule falls at the Schiller-Naumann terminal velocity", "[air_drag]") {
  // 300 um, 1100 kg/m^3 in air: v_t = 1.257 m/s, Re = 25 (f = 3.2; Stokes would give 2.98 m/s). The
  // terminal velocity is the scheme's exact fixed point: from rest, after 2.5 s (tau_eff = tau_p /
  // (f + Re f') = 0.304 s / 3.31 = 0.092 s: 27 of them) the transient is e^-27 = 2e-12 of v_t.
  // Tolerance 1e-8 relative: round-off of 5e4 steps; the 0.687 exponent changed by 0.01 moves
  // v_t by 1.3 %, buoyancy (1.1e-3) reversed by 0.16 %
  const double d = 300e-6, rho_p = 1100;
  const double vt = schiller_naumann_terminal(d, rho_p, kMuAir, kRhoAir);
  REQUIRE(vt == Approx(1.257).epsilon(1e-3));
  REQUIRE(kRhoAir * vt * d / kMuAir == Approx(25.0).epsilon(1e-2));
  Engine e = one_granule(d, rho_p, air(DragLaw::schiller_naumann), {0, 0, -kG}, 5e-5);
  e.run(50000);
  CHECK(-e.particles().v[0].z == Approx(vt).epsilon(1e-8));
  // Stokes on the same granule: 2.98 m/s, the Stokes value (not reached by 2.5 s = 8 tau_p: checked
  // against the transient, tolerance v_t h / 2 as above)
  Engine s = one_granule(d, rho_p, air(DragLaw::stokes), {0, 0, -kG}, 5e-5);
  s.run(50000);
  const double tau = rho_p * d * d / (18 * kMuAir), vs = (rho_p - kRhoAir) * kG * d * d / (18 * kMuAir);
  CHECK(-s.particles().v[0].z == Approx(vs * (1 - std::exp(-s.time() / tau))).margin(0.5 * vs * 5e-5 / tau));
}

TEST_CASE("a granule in a moving gas without gravity relaxes to the gas velocity", "[air_drag]") {
  const Vec3 u{0.3, -0.2, 0.1};  // m/s
  // Stokes: v(t) = u (1 - exp(-t / tau_p)) along u, 100 um, 1650 kg/m^3: tau_p = 50.6 ms
  const double d = 100e-6, rho_p = 1650, dt = 1e-5;
  const double tau = rho_p * d * d / (18 * kMuAir);
  Engine s = one_granule(d, rho_p, air(DragLaw::stokes, kMuAir, kRhoAir, u), {0, 0, 0}, dt);
  const double tol = 0.5 * norm(u) * dt / tau;  // v_t h / 2, as above
  for (int k = 1; k <= 6; ++k) {
    s.run(static_cast<std::int64_t>(std::llround(0.5 * tau / dt)));
    const Vec3 expect = u * (1 - std::exp(-s.time() / tau));
    INFO("t = " << s.time() << " s");
    CHECK(norm(s.particles().v[0] - expect) < tol);
  }
  // Schiller-Naumann: the slip shrinks at least as fast as in Stokes (f >= 1) and the granule ends
  // at u (after 20 tau_p: e^-20 = 2e-9 of |u|)
  const double dtn = 5 * dt;
  Engine n = one_granule(d, rho_p, air(DragLaw::schiller_naumann, kMuAir, kRhoAir, u), {0, 0, 0}, dtn);
  n.run(static_cast<std::int64_t>(std::llround(2.0 * tau / dtn)));
  CHECK(norm(n.particles().v[0] - u) < norm(u) * std::exp(-2.0) * (1 + 1e-3));
  n.run(static_cast<std::int64_t>(std::llround(18.0 * tau / dtn)));
  CHECK(norm(n.particles().v[0] - u) < 1e-8 * norm(u));
}

TEST_CASE("buoyancy: in a dense fluid a heavy granule sinks slower and a light one rises", "[air_drag]") {
  // A water-like fluid (mu = 1e-3 Pa s, rho_f = 1000 kg/m^3), 50 um granules, Stokes (Re <= 0.1):
  // v_t = (rho_p - rho_f) g d^2 / (18 mu): 2500 kg/m^3 sinks at 2.04 mm/s (without buoyancy 3.41: a
  // reversed buoyancy gives 4.77), 500 kg/m^3 rises at 0.68 mm/s. After 30 tau_p the transient is
  // e^-30: tolerance 1e-9 relative (round-off)
  const double d = 50e-6, mu = 1e-3, rho_f = 1000;
  for (double rho_p : {2500.0, 500.0}) {
    INFO("rho_p = " << rho_p);
    const double tau = rho_p * d * d / (18 * mu), dt = tau / 1000;
    Engine e = one_granule(d, rho_p, air(DragLaw::stokes, mu, rho_f), {0, 0, -kG}, dt);
    e.run(30000);
    const double vt = (rho_p - rho_f) * kG * d * d / (18 * mu);
    CHECK(-e.particles().v[0].z == Approx(vt).epsilon(1e-9));
  }
}

TEST_CASE("a coarse-grained parcel (alpha = 4) falls at the real granule's terminal velocity", "[air_drag][scale]") {
  // A 1.2 mm parcel standing for 64 real granules of 300 um, 1100 kg/m^3: the drag x alpha^3 of one
  // real granule's at the same slip, so the real 1.257 m/s (a real 1.2 mm granule falls at 4.80 m/s,
  // Re 380). Tolerance as in the Schiller-Naumann test.
  const double d = 300e-6, rho_p = 1100, alpha = 4;
  const double vt = schiller_naumann_terminal(d, rho_p, kMuAir, kRhoAir);
  Engine e = one_granule(alpha * d, rho_p, air(DragLaw::schiller_naumann, kMuAir, kRhoAir, {}, alpha), {0, 0, -kG}, 5e-5);
  e.run(50000);
  CHECK(-e.particles().v[0].z == Approx(vt).epsilon(1e-8));
  CHECK(schiller_naumann_terminal(alpha * d, rho_p, kMuAir, kRhoAir) == Approx(4.80).epsilon(1e-2));
  // Stokes: the parcel (200 um for 50 um granules) relaxes with the real granule's tau_p = 8.44 ms
  const double ds = 50e-6, dt = 2e-6;
  const double tau = rho_p * ds * ds / (18 * kMuAir), vs = (rho_p - kRhoAir) * kG * ds * ds / (18 * kMuAir);
  Engine s = one_granule(alpha * ds, rho_p, air(DragLaw::stokes, kMuAir, kRhoAir, {}, alpha), {0, 0, -kG}, dt);
  for (int k = 1; k <= 10; ++k) {
    s.run(static_cast<std::int64_t>(std::llround(0.5 * tau / dt)));
    INFO("t = " << s.time() << " s");
    CHECK(-s.particles().v[0].z == Approx(vs * (1 - std::exp(-s.time() / tau))).margin(0.5 * vs * dt / tau));
  }
}

TEST_CASE("drag gives the same bits for 1 and 2 threads", "[air_drag][threads]") {
  // 1200 granules (above the engine's one-thread threshold of 1024) on a lattice, random velocities,
  // Schiller-Naumann in a moving gas, with a floor they fall onto
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    ContactModel m = ContactModel::single(law(), linear_pair(1e3, 0.5, 0.5), 1650);
    int wall = m.add_material("wall", 0);
    m.set_pair(0, wall, linear_pair(1e3, 0.5, 0.5));
    EngineSettings s;
    s.skin = 5e-5;
    s.gravity = {0, 0, -kG};
    s.air = air(DragLaw::schiller_naumann, kMuAir, kRhoAir, {0.5, 0, 0.2}, 2);
    Engine e(std::move(m), s);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> N(0.0, 0.3);
    for (int i = 0; i < 1200; ++i) {
      const std::size_t k = e.add_granule({1.1e-3 * (i % 12), 1.1e-3 * ((i / 12) % 10), 0.6e-3 + 1.1e-3 * (i / 120)}, 0.5e-3, 0);
      e.particles().v[k] = {N(rng), N(rng), N(rng)};
    }
    auto floor = std::make_unique<PlaneWall>(Vec3{0, 0, 0}, Vec3{0, 0, 1});
    floor->set_material(wall);
    e.add_wall(std::move(floor));
    e.set_time_step(e.time_step_info().contact_time / 20);
    std::size_t most = 0;
    for (int k = 0; k < 20; ++k) {
      e.run(100);
      most = std::max(most, e.contacts());
    }
    REQUIRE(most > 10);  // collisions, not free flight only
    return e;
  };
  const int max_threads = omp_get_max_threads();
  Engine a = run(1);
  Engine b = run(2);
  omp_set_num_threads(max_threads);
  REQUIRE(a.particles().size() == b.particles().size());
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    INFO("granule " << i);
    REQUIRE(a.particles().id[i] == b.particles().id[i]);
    REQUIRE(a.particles().x[i] == b.particles().x[i]);
    REQUIRE(a.particles().v[i] == b.particles().v[i]);
    REQUIRE(a.particles().f[i] == b.particles().f[i]);
  }
}
