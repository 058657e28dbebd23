// Granules against mesh walls (OpenVDB distance fields): weight, restitution and contact time against
// the analytic plane, frame equivalence, friction drag, a die corner, and no leak at high speed.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "helpers.h"
#include "mesh_generate.h"
#include "mesh_wall.h"
#include "motion_profiles.h"

using namespace tiledem;
using namespace tiledem::test;

namespace {

const double kR = 0.5e-3, kRho = 2000, kKn = 1e4, kG = 9.81;

// A 20 x 20 x 5 mm plate with its top face at z = 0, voxel r/4.
std::shared_ptr<const DistanceField> plate_field() {
  FlatPlateParams p;
  p.length_x_m = 0.02;
  p.width_y_m = 0.02;
  p.thickness_m = 0.005;
  SdfOptions o;
  o.voxel_m = kR / 4;
  o.half_band_voxels = half_band_voxels_for(o.voxel_m, kR, 0.1e-3);
  o.interior_band_voxels = 4;
  static std::shared_ptr<const DistanceField> f = std::make_shared<const DistanceField>(flat_plate(p), o);
  return f;
}

std::unique_ptr<Wall> plate_wall(bool mesh) {
  std::unique_ptr<Wall> w;
  if (mesh) w = std::make_unique<MeshWall>(plate_field());
  else w = std::make_unique<PlaneWall>(Vec3{0, 0, 0}, Vec3{0, 0, 1});
  w->set_material(1);
  w->set_name(mesh ? "mesh plate" : "plane");
  return w;
}

struct Bounce {
  double e, duration;
};

Bounce bounce(bool mesh) {
  Engine eng = make_engine(law(), linear_pair(kKn, 0.5, 0.5), kRho, 0.1e-3);
  eng.add_wall(plate_wall(mesh));
  eng.add_granule({0, 0, kR + 1e-6}, kR, 0);
  const double v = 0.3;
  eng.particles().v[0] = {0, 0, -v};
  double tc = M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn);
  eng.set_time_step(tc / 500);
  double t0 = -1, t1 = -1;
  for (int k = 0; k < 5000 && t1 < 0; ++k) {
    eng.step();
    bool touch = norm(eng.walls()[0]->force()) > 0;
    if (touch && t0 < 0) t0 = eng.time();
    if (!touch && t0 >= 0) t1 = eng.time();
  }
  REQUIRE(t1 > 0);
  return {eng.particles().v[0].z / v, t1 - t0};
}

}  // namespace

TEST_CASE("granule resting on a mesh plate: the wall force equals its weight", "[wall][mesh]") {
  Engine eng = make_engine(law(), linear_pair(kKn, 0.5, 0.5), kRho, 0.1e-3, {0, 0, -kG});
  eng.add_wall(plate_wall(true));
  eng.add_granule({1e-3, 2e-3, kR}, kR, 0);
  eng.set_time_step(M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn) / 50);
  eng.run(20000);  // ~400 contact times: the e = 0.5 oscillation has decayed by exp(-zeta omega t) ~ e^-500
  const Vec3 f = eng.walls()[0]->force();
  const double w = sphere_mass(kR, kRho) * kG;
  // Static equilibrium: exact up to the decayed oscillation and round-off; the face normal from the
  // field is exact to float precision (1e-7), which bounds the sideways force.
  CHECK(f.z == Approx(-w).epsilon(1e-6));
  CHECK(std::fabs(f.x) < 1e-6 * w);
  CHECK(std::fabs(f.y) < 1e-6 * w);
  // Resting overlap m g / k_n, with the field's face values exact to float precision (~1e-9 m here)
  CHECK(eng.particles().x[0].z == Approx(kR - w / kKn).margin(1e-8));
}

TEST_CASE("bounce on a mesh plate: same restitution and contact time as on the analytic plane", "[wall][mesh]") {
  Bounce a = bounce(false), b = bounce(true);
  // On a face the field is the exact distance (float precision, 1e-7 relative of ~1e-4 m): the two
  // contacts differ by far less than the 1e-3 asked; the duration by at most one step (tc/500).
  CHECK(b.e == Approx(a.e).epsilon(1e-3));
  CHECK(a.e == Approx(0.5).epsilon(3e-3));
  CHECK(std::fabs(b.duration - a.duration) <= 1.01 * (a.duration / 500));
}

TEST_CASE("a plate moving under a granule drags it as Coulomb friction predicts", "[wall][mesh][friction]") {
  // The plate starts moving at u; friction mu m g accelerates the granule (a = mu g) and spins it
  // until the contact point moves with the plate, at t* = u / (3.5 mu g), after which it rolls at
  // v = 2/7 u (rigid-body theory of a sphere on a belt).
  const double mu = 0.3, u = 0.05;
  Engine eng = make_engine(law(), linear_pair(kKn, 0.5, mu), kRho, 0.1e-3, {0, 0, -kG});
  std::unique_ptr<Wall> w = plate_wall(true);
  w->set_motion(std::make_unique<ScriptedMotion>(std::make_shared<Translation>(Vec3{}, Vec3{u, 0, 0})));
  w->set_active(true, 0.0);
  eng.add_wall(std::move(w));
  const double m = sphere_mass(kR, kRho);
  eng.add_granule({0, 0, kR - m * kG / kKn}, kR, 0);
  eng.set_time_step(M_PI * std::sqrt(m / kKn) / 50);
  const double ts = u / (3.5 * mu * kG);
  eng.run((std::int64_t)(0.5 * ts / eng.dt()));
  double v1 = eng.particles().v[0].x, t1 = eng.time();
  // Sliding phase: a = mu g (the spring's start-up oscillation averages out; 1e-2 relative)
  CHECK(v1 / t1 == Approx(mu * kG).epsilon(1e-2));
  eng.run((std::int64_t)(2.0 * ts / eng.dt()));
  // Rolling with the plate: 2/7 u, to 1 % (the tangential spring's elastic oscillation)
  CHECK(eng.particles().v[0].x == Approx(2.0 / 7.0 * u).epsilon(1e-2));
}

TEST_CASE("a granule rests in a die corner made of a floor wall and a side wall", "[wall][mesh][corner]") {
  // One distance field gives one nearest-surface contact, so a granule in the concave floor-wall edge
  // of a single-field die sees one face at a time and chatters between them (docs/walls.md). A die
  // whose floor and side walls are separate walls (separate fields) gives one contact per face: the
  // granule comes to rest in the edge with the two walls carrying its weight. Gravity is tilted 20
  // degrees towards the side wall x = -5 mm.
  FlatPlateParams fp;
  fp.length_x_m = 0.02;
  fp.width_y_m = 0.02;
  fp.thickness_m = 0.004;
  SdfOptions o;
  o.voxel_m = kR / 4;
  o.half_band_voxels = half_band_voxels_for(o.voxel_m, kR, 0.1e-3);
  o.interior_band_voxels = 4;
  auto field = std::make_shared<const DistanceField>(flat_plate(fp), o);
  auto floor = std::make_unique<MeshWall>(field);
  floor->set_material(1);
  floor->set_name("floor");
  auto side = std::make_unique<MeshWall>(field);  // the same plate stood up: top face at x = -5 mm
  side->set_material(1);
  side->set_name("side");
  RigidState side_pose;
  side_pose.position = {-0.005, 0, 0};
  side_pose.orientation = Quat::axis_angle({0, 1, 0}, M_PI / 2);  // body +z (top face) -> world +x
  side->set_placement(side_pose);
  const double a = 20 * M_PI / 180;
  // With the paper's rolling resistance (a free sphere would keep rolling back and forth in the edge)
  PairCoeffs c = linear_pair(kKn, 0.5, 0.5, 2.0 / 7.0, 0.2);
  c.zeta_r = 0.3;
  Engine eng = make_engine(law(RollingLaw::epsd), c, kRho, 0.1e-3, {-kG * std::sin(a), 0, -kG * std::cos(a)});
  eng.add_wall(std::move(floor));
  eng.add_wall(std::move(side));
  eng.add_granule({-0.005 + kR + 0.2e-3, 0, kR + 0.2e-3}, kR, 0);
  eng.set_time_step(M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn) / 50);
  eng.run(40000);
  const auto& q = eng.particles();
  const double m = sphere_mass(kR, kRho), wgt = m * kG;
  INFO("position " << q.x[0].x << " " << q.x[0].z << ", velocity " << norm(q.v[0]));
  CHECK(norm(q.v[0]) < 1e-6);
  // Static equilibrium: the two walls together carry the weight (1e-6 relative). How it splits
  // between floor and side depends on the friction history (frictional contacts are statically
  // indeterminate), but each wall pushes, and each overlap is its normal force over k_n.
  const Vec3 ff = eng.walls()[0]->force(), fs = eng.walls()[1]->force();
  CHECK(norm(ff + fs - eng.settings().gravity * m) < 1e-6 * wgt);
  CHECK(-ff.z > 0.5 * wgt);
  CHECK(-fs.x > 0.1 * wgt);
  // Overlaps: the field is exact on the faces (float precision, ~1e-9 m here)
  CHECK(q.x[0].z == Approx(kR - (-ff.z) / kKn).margin(1e-8));
  CHECK(q.x[0].x == Approx(-0.005 + kR - (-fs.x) / kKn).margin(1e-8));
}

TEST_CASE("a granule with rolling resistance on a turning plate turns with it", "[wall][mesh][rolling]") {
  // The plate (top face z = 0) turns about the x axis through the granule's contact point, at
  // Omega = 2 rad/s, by a waypoint motion (the production ScriptedMotion). The granule (r = 0.5 mm,
  // EPSD mu_r = 0.1) starts at rest on the plate in the plate's frame: v = Omega x c, w = Omega.
  // In the plate's frame the granule stays at rest: the centrifugal acceleration Omega^2 r = 2e-3 m/s^2
  // is 2e-4 g, the Coriolis force is zero at rest, and the tilt theta = Omega t <= 4e-3 rad over the
  // 2 ms run stays far below what rolling resistance (atan mu_r = 0.1 rad) and friction hold. So the
  // granule turns with the plate: its spin stays Omega and its centre follows the plate. The rolling
  // spring only takes up the growing gravity torque m g r sin(theta): its angle drifts at
  // m g r Omega / k_r = 1.8e-4 rad/s (k_r = 2.25 k_n mu_r^2 r^2), the tangential spring at
  // m g Omega / (k_t r) = 1.4e-5 rad/s: the spin matches Omega to 1e-4; asserted to 1e-3.
  // Leaving the wall's spin out of the relative spin the rolling law sees makes it brake the
  // granule's absolute spin: the spring torque reaches its cap mu_r r m g after 5 us and then slows
  // the spin by mu_r g / (1.4 r) = 1400 rad/s^2, 2.8 rad/s in 2 ms.
  const double omega = 2.0, t_end = 2e-3, mu_r = 0.1;
  MotionSpec turn;
  turn.kind = "waypoints";
  turn.times_s = {0, 1};
  turn.positions_m = {{0, 0, 0}, {0, 0, 0}};
  turn.angles_rad = {0, omega};
  turn.axis = {1, 0, 0};
  auto profile = std::shared_ptr<const MotionProfile>(make_motion(turn));
  for (bool mesh : {false, true}) {
    INFO((mesh ? "mesh plate" : "plane"));
    PairCoeffs c = linear_pair(kKn, 0.5, 0.5, 2.0 / 7.0, mu_r);
    c.zeta_r = 0.3;
    Engine eng = make_engine(law(RollingLaw::epsd), c, kRho, 0.1e-3, {0, 0, -kG});
    std::unique_ptr<Wall> w = plate_wall(mesh);
    w->set_motion(std::make_unique<ScriptedMotion>(profile));
    w->set_active(true, 0.0);
    eng.add_wall(std::move(w));
    const double m = sphere_mass(kR, kRho), z0 = kR - m * kG / kKn;  // resting overlap m g / k_n
    eng.add_granule({0, 0, z0}, kR, 0);
    eng.particles().v[0] = cross(Vec3{omega, 0, 0}, Vec3{0, 0, z0});
    eng.particles().w[0] = {omega, 0, 0};
    eng.set_time_step(M_PI * std::sqrt(m / kKn) / 50);
    eng.run(static_cast<std::int64_t>(t_end / eng.dt()));
    const double th = omega * eng.time();
    const auto& q = eng.particles();
    INFO("spin " << q.w[0].x << " " << q.w[0].y << " " << q.w[0].z << " rad/s at t = " << eng.time() << " s");
    REQUIRE(eng.walls()[0]->state().angular_velocity.x == Approx(omega));
    CHECK(q.w[0].x == Approx(omega).epsilon(1e-3));
    CHECK(std::fabs(q.w[0].y) < 1e-3 * omega);
    CHECK(std::fabs(q.w[0].z) < 1e-3 * omega);
    // The centre rides on the plate: R_x(theta) (0, 0, z0), to the springs' deflections (< 1e-10 m)
    CHECK(norm(q.x[0] - Vec3{0, -z0 * std::sin(th), z0 * std::cos(th)}) < 1e-9);
  }
}

TEST_CASE("granules at the largest filling speed do not leak through a mesh wall", "[wall][mesh]") {
  // 5 m/s (twice the speed of a fall from a 0.3 m hopper) onto the 5 mm plate, dt = t_c / 20: the
  // largest overlap v sqrt(m/k) ~ 5e-5 m is 10 % of r, well inside the interior band.
  Engine eng = make_engine(law(), linear_pair(kKn, 0.5, 0.5), kRho, 0.1e-3);
  eng.add_wall(plate_wall(true));
  for (int k = 0; k < 9; ++k) {
    std::size_t i = eng.add_granule({(k % 3 - 1) * 3e-3, (k / 3 - 1) * 3e-3, 2e-3}, kR, 0);
    eng.particles().v[i] = {0.5 * (k % 2), 0, -5.0};
  }
  eng.set_time_step(M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn) / 20);
  double zmin = 1;
  for (int k = 0; k < 2000; ++k) {
    eng.step();
    for (const auto& x : eng.particles().x) zmin = std::min(zmin, x.z);
  }
  CHECK(zmin > 0.8 * kR);  // never more than 20 % of r into the wall
  for (const auto& v : eng.particles().v) CHECK(v.z > 0);  // all bounced
}
