// The neighbour-list rebuild criterion (Engine::rebuild_needed): a list kept between builds must
// never miss a contact, and a rigid motion of the whole bed (a charge carried by its feed shoe)
// must not make it rebuild.
//
// The reference for "never misses" is the same run with the list rebuilt at every step
// (Engine::invalidate before each step): every contact is then found at the first step it exists.
// Each set-up is run from several start gaps spread over two skins, so that the build at which
// the approaching pair was last left out falls at every phase of the rebuild cycle: a criterion
// that lets anything travel more than one skin relative to the rest misses the contact for one
// or more steps at some phase.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>

#include "helpers.h"

using namespace tiledem;
using namespace tiledem::test;

namespace {

constexpr double kR = 5e-4;      // granule radius, m
constexpr double kSkin = 1e-4;   // m
constexpr double kRho = 2500;    // kg/m^3
constexpr double kDt = 1e-6;     // s; t_c = pi sqrt(m_eff / k) = 8.0e-5 s for two granules at k = 1000 N/m: t_c / 80

// A wall motion given by a function of simulated time (the tests' translations and rotations).
class FnMotion : public WallMotion {
 public:
  explicit FnMotion(std::function<RigidState(double)> f) : f_(std::move(f)) {}
  RigidState advance(const MotionInput& in) override { return f_(in.t_s); }
  std::unique_ptr<WallMotion> clone() const override { return std::make_unique<FnMotion>(f_); }
  char kind() const override { return 't'; }

 private:
  std::function<RigidState(double)> f_;
};

// The motion of a wall translating at constant velocity v (m/s) from its placement at t = 0.
std::unique_ptr<WallMotion> translation(const Vec3& v) {
  return std::make_unique<FnMotion>([v](double t) {
    RigidState s;
    s.position = t * v;
    s.velocity = v;
    return s;
  });
}

Engine make(double skin = kSkin) {
  Engine eng = make_engine(law(), linear_pair(1000, 0.5, 0.5), kRho, skin);
  eng.set_time_step(kDt, TimeStepInfo{});
  return eng;
}

void fix(Engine& eng, std::size_t i) {
  eng.particles().inv_mass[i] = 0;
  eng.particles().inv_inertia[i] = 0;
}

// A 2 x 2 x 2 cluster of granules 0.4 skin apart (their pairs listed, not touching), its front face
// at x = x_front, moving at v.
void add_cluster(Engine& eng, double x_front, const Vec3& v) {
  const double pitch = 2 * kR + 0.4 * kSkin;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) {
        std::size_t g = eng.add_granule({x_front - kR - i * pitch, (j - 0.5) * pitch, (k - 0.5) * pitch}, kR, 0);
        eng.particles().v[g] = v;
      }
}

// First step with a granule pair (pairs) or granule-wall contact (walls) touching, and the
// positions at the end, sorted by granule id.
struct Trace {
  std::int64_t first_pair = -1, first_wall = -1;
  std::vector<Vec3> x;
  int builds = 0;
};

Trace run(Engine& eng, int steps, bool every_step) {
  Trace t;
  for (int s = 0; s < steps; ++s) {
    if (every_step) eng.invalidate();
    eng.step();
    if (t.first_pair < 0 && eng.contacts() > 0) t.first_pair = eng.steps();
    std::int64_t zw = 0;
    for (auto z : eng.particles().wall_contacts) zw += z;
    if (t.first_wall < 0 && zw > 0) t.first_wall = eng.steps();
  }
  const auto& p = eng.particles();
  t.x.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) t.x[p.id[i]] = p.x[i];
  t.builds = eng.neighbours().builds;
  return t;
}

// Runs `setup` (start gap g, m) kept and rebuilt every step, from start gaps over two skins;
// the contact must come at the same step, and the runs must end at the same positions (to 1 nm:
// the summation order may differ after a re-sort, the missed force of one step would move the
// cluster by about k delta dt^2 / m ~ 1e-6 m). Returns the kept runs' builds, summed.
int compare_to_every_step(const std::function<void(Engine&, double)>& setup, int steps) {
  int builds = 0;
  for (int k = 0; k < 12; ++k) {
    const double gap = kSkin * (1.0 + 2.0 * k / 12.0);  // left out at the first build: gap > skin
    Engine a = make(), b = make();
    setup(a, gap);
    setup(b, gap);
    Trace kept = run(a, steps, false), every = run(b, steps, true);
    INFO("start gap " << gap << " m");
    REQUIRE((every.first_pair >= 0 || every.first_wall >= 0));  // something touches in the run
    REQUIRE(kept.first_pair == every.first_pair);
    REQUIRE(kept.first_wall == every.first_wall);
    for (std::size_t i = 0; i < kept.x.size(); ++i) REQUIRE(norm(kept.x[i] - every.x[i]) < 1e-9);
    builds += kept.builds;
  }
  return builds;
}

}  // namespace

TEST_CASE("a translating cluster meets a fixed granule at the same step as with a rebuild every step", "[neighbour][rebuild]") {
  // Travel 1.3 um per step (1.3 m/s): the 3 skins to contact take 230 steps, with 2-3 builds.
  int builds = compare_to_every_step(
      [](Engine& e, double gap) {
        add_cluster(e, 0, {1.3, 0.05, -0.02});
        std::size_t g = e.add_granule({gap + kR, -0.5 * (2 * kR + 0.4 * kSkin), -0.5 * (2 * kR + 0.4 * kSkin)}, kR, 0);
        fix(e, g);
      },
      400);
  CHECK(builds > 12);  // the kept runs did rebuild on the way
}

TEST_CASE("a translating cluster meets a fixed wall at the same step as with a rebuild every step", "[neighbour][rebuild]") {
  compare_to_every_step(
      [](Engine& e, double gap) {
        add_cluster(e, 0, {1.3, 0, 0});
        auto w = std::make_unique<PlaneWall>(Vec3{gap, 0, 0}, Vec3{-1, 0, 0});
        w->set_material(1);
        e.add_wall(std::move(w));
      },
      400);
}

TEST_CASE("a wall carried with a granule cluster meets a granule at rest at the same step as with a rebuild every step", "[neighbour][rebuild]") {
  // The cluster and the plane behind it travel together (nothing moves relative to each other: the
  // case the criterion makes free) towards a granule at rest 5 mm beside the cluster, `gap` ahead of
  // the plane; the plane meets it.
  compare_to_every_step(
      [](Engine& e, double gap) {
        const Vec3 v{1.3, 0, 0};
        add_cluster(e, 0, v);
        const double x_plane = -(4 * kR + 0.4 * kSkin) - 0.3 * kSkin;  // 0.3 skin behind the cluster's back
        auto w = std::make_unique<PlaneWall>(Vec3{x_plane, 0, 0}, Vec3{1, 0, 0});
        w->set_material(1);
        w->set_motion(translation(v));
        e.add_wall(std::move(w));
        e.add_granule({x_plane + gap + kR, 5e-3, 0}, kR, 0);  // free, at rest (a fixed one feels no wall)
      },
      400);
}

TEST_CASE("a wall rotating about a far pivot meets a granule at rest at the same step as with a rebuild every step", "[neighbour][rebuild]") {
  // The plane y = 0 turns about the z axis through the origin; the granule is 50 mm out along x, so
  // the plane rises there at L omega = 1.3 m/s: the lever of the criterion must be that 50 mm.
  constexpr double L = 0.05, omega = 1.3 / L;
  compare_to_every_step(
      [](Engine& e, double gap) {
        auto w = std::make_unique<PlaneWall>(Vec3{0, 0, 0}, Vec3{0, 1, 0});
        w->set_material(1);
        w->set_motion(std::make_unique<FnMotion>([](double t) {
          RigidState s;
          s.orientation = Quat::axis_angle({0, 0, 1}, omega * t);
          s.angular_velocity = {0, 0, omega};
          return s;
        }));
        e.add_wall(std::move(w));
        e.add_granule({L, gap + kR, 0}, kR, 0);  // free, at rest (a fixed one feels no wall)
      },
      400);
}

TEST_CASE("a bed translating rigidly with its walls builds its list once", "[neighbour][rebuild]") {
  // 4 x 4 x 4 granules 0.4 skin apart in a closed box 0.3 skin clear of them, bed and box moving
  // at (0.3, 0.2, -0.1) m/s for 0.002 s: 0.75 mm, 7.5 skins. Displacement-only criteria rebuilt
  // whenever 2 |u| > skin (15 times here); relative to each other and to the box nothing moves.
  Engine eng = make();
  const Vec3 v{0.3, 0.2, -0.1};
  const double pitch = 2 * kR + 0.4 * kSkin;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) eng.particles().v[eng.add_granule({i * pitch, j * pitch, k * pitch}, kR, 0)] = v;
  const double c = 0.3 * kSkin + kR;
  std::vector<std::unique_ptr<Wall>> box;
  add_box_walls(box, {-c, -c, -c}, {3 * pitch + c, 3 * pitch + c, 3 * pitch + c}, 1, "box_", false);
  for (auto& w : box) {
    w->set_motion(translation(v));
    eng.add_wall(std::move(w));
  }
  eng.run(2000);
  CHECK(eng.contacts() == 0);
  REQUIRE(eng.neighbours().builds == 1);
  // The list still holds every pair of lattice neighbours (0.4 skin apart): 3 * 4 * 4 * 3
  REQUIRE(eng.neighbours().pairs() >= 144);
}

TEST_CASE("granules falling rigidly out of the domain are removed at the first step they are outside", "[neighbour][rebuild]") {
  // A 2 x 2 x 2 cluster in free fall from rest, nothing touching: no pair moves relative to another,
  // so the pair bound alone would keep the list (and the domain check, made at rebuilds) for ever.
  // The cluster's lower centres start 1 mm above the domain's floor and cross it at t = sqrt(2 h / g)
  // (velocity Verlet is exact under a constant force); the removal must come at that step, as with a
  // rebuild every step (LAMMPS finds lost atoms at reneighbouring: a criterion must reneighbour then).
  auto setup = [](Engine& e) {
    add_cluster(e, 0, {0, 0, 0});
  };
  auto make_falling = [](double skin) {
    ContactModel m = ContactModel::single(law(), linear_pair(1000, 0.5, 0.5), kRho);
    EngineSettings s;
    s.skin = skin;
    s.gravity = {0, 0, -9.81};
    s.domain_lo = {-0.01, -0.01, -0.5 * (2 * kR + 0.4 * kSkin) - 1e-3};  // 1 mm below the lower centres
    s.domain_hi = {0.01, 0.01, 0.01};
    Engine e(std::move(m), s);
    e.set_time_step(kDt, TimeStepInfo{});
    return e;
  };
  Engine kept = make_falling(kSkin), every = make_falling(kSkin);
  setup(kept);
  setup(every);
  // 1 mm at g: t = sqrt(2e-3 / 9.81) = 14.3 ms = 14 300 steps; 20 000 steps also drop the upper layer
  // (1.04 mm higher: 20.2 ms)
  std::int64_t first_kept = -1, first_every = -1, all_kept = -1, all_every = -1;
  for (int s = 0; s < 21000; ++s) {
    every.invalidate();
    every.step();
    kept.step();
    if (first_every < 0 && every.removed() > 0) first_every = every.steps();
    if (first_kept < 0 && kept.removed() > 0) first_kept = kept.steps();
    if (all_every < 0 && every.removed() == 8) all_every = every.steps();
    if (all_kept < 0 && kept.removed() == 8) all_kept = kept.steps();
  }
  INFO("first removal at step " << first_kept << " (rebuilt every step: " << first_every << "), all 8 at "
                                << all_kept << " (" << all_every << ")");
  REQUIRE(first_every > 14000);
  REQUIRE(first_every < 14600);
  CHECK(first_kept == first_every);
  CHECK(all_kept == all_every);
  CHECK(kept.particles().size() == 0);
  CHECK(kept.neighbours().builds < 10);  // the fall itself rebuilt nothing: only the removals did
}

// wall_motion_bound against the body-frame moves it bounds, sampled: granule displacements u in the
// box [lo, hi] with |u| <= dmax, build positions x_b within `lever` of the wall's build pivot, the
// wall translated by a and turned by theta. The move in the body frame is
// q_now^-1 (x_b + u - p_now) - q_b^-1 (x_b - p_b); its L1 norm bounds a mesh wall's gap change (the
// trilinear sample is 1-Lipschitz per axis), its Euclidean norm an exact distance's.
TEST_CASE("the wall move bound holds in the norm of each wall's gap: L1 for mesh walls, L2 for exact distances", "[neighbour][rebuild]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  auto l1 = [](const Vec3& v) { return std::fabs(v.x) + std::fabs(v.y) + std::fabs(v.z); };
  double worst_l1_over_l2_bound = 0;  // how far the L1 move exceeds the Euclidean bound (>1: L2 is unsafe for mesh walls)
  for (int trial = 0; trial < 400; ++trial) {
    const bool rotate = trial % 2 == 1;
    const Vec3 a{1e-4 * U(rng), 1e-4 * U(rng), 1e-4 * U(rng)};
    const Vec3 lo{-1e-4 + 0.5e-4 * U(rng), -1e-4 + 0.5e-4 * U(rng), -1e-4 + 0.5e-4 * U(rng)};
    const Vec3 hi{1e-4 + 0.5e-4 * U(rng), 1e-4 + 0.5e-4 * U(rng), 1e-4 + 0.5e-4 * U(rng)};
    const double dmax = 1.2e-4;  // every box corner is within 1.73 x 1.5e-4: some u are cut by dmax
    const Vec3 pb{0.01 * U(rng), 0.01 * U(rng), 0.01 * U(rng)};
    const Quat qb = rotate ? Quat::axis_angle({U(rng), U(rng), U(rng) + 2}, U(rng)) : Quat{};
    const double theta = rotate ? 1e-3 * (1 + U(rng)) : 0;
    const Quat qn = rotate ? (Quat::axis_angle({U(rng), U(rng), U(rng) + 2}, theta) * qb).normalized() : qb;
    const Quat dq = qn * qb.conjugate();
    const double th = 2 * std::atan2(std::sqrt(dq.x * dq.x + dq.y * dq.y + dq.z * dq.z), std::fabs(dq.w));
    const double lever = 0.02;
    const bool aligned = !rotate;
    const double b_l1 = wall_motion_bound(dmax, lo, hi, a, th, lever, aligned, true);
    const double b_l2 = wall_motion_bound(dmax, lo, hi, a, th, lever, aligned, false);
    for (int s = 0; s < 200; ++s) {
      Vec3 u{lo.x + (hi.x - lo.x) * (0.5 + 0.5 * U(rng)), lo.y + (hi.y - lo.y) * (0.5 + 0.5 * U(rng)),
             lo.z + (hi.z - lo.z) * (0.5 + 0.5 * U(rng))};
      if (s % 4 == 0) u = {s % 8 ? lo.x : hi.x, s % 16 < 8 ? lo.y : hi.y, hi.z};  // corners
      if (norm(u) > dmax) u = u * (dmax / norm(u));  // still in the box: the box holds 0
      Vec3 dir{U(rng), U(rng), U(rng)};
      const Vec3 xb = pb + lever * U(rng) * normalized(dir);
      const Vec3 move = qn.inverse_rotate(xb + u - (pb + a)) - qb.inverse_rotate(xb - pb);
      REQUIRE(norm(move) <= b_l2 * (1 + 1e-9));
      REQUIRE(l1(move) <= b_l1 * (1 + 1e-9));
      worst_l1_over_l2_bound = std::max(worst_l1_over_l2_bound, l1(move) / b_l2);
    }
  }
  // The sampled L1 moves pass the Euclidean bound: a mesh wall needs its own (with 1e-9 slack, round-off)
  CHECK(worst_l1_over_l2_bound > 1.2);
}
