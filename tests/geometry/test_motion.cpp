// Motion profiles: positions at knots, velocities vs finite differences of positions, angular velocity
// vs finite differences of the orientation, CSV tables and their errors, oscillation, expressions, the
// factory.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "motion_profiles.h"

using namespace tiledem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Finite-difference step and the tolerance it allows. Central differences of a function with
// |x'''| <= M3 err by tau^2 M3 / 6 plus rounding ~ eps |x| / tau. Every profile below has |x| <= 1 (m, or
// quaternion components) and |x'''| <= 1000 per s^3 (the largest: the oscillation's angle, theta''' =
// 0.05 (6 pi)^3 = 335 rad/s^3, counted twice in omega = 2 q' q*): tau = 1e-5 s gives 1.7e-8 + 4.4e-11,
// so 3e-8 covers both.
constexpr double kTau = 1e-5;
constexpr double kFdTol = 3e-8;

// omega from the orientation: q' q* = (0, omega / 2) for a unit quaternion q(t).
Vec3 omega_fd(const MotionProfile& m, double t) {
  const Quat qp = m.at(t + kTau).orientation, qm = m.at(t - kTau).orientation, q = m.at(t).orientation;
  const Quat dq{(qp.w - qm.w) / (2 * kTau), (qp.x - qm.x) / (2 * kTau), (qp.y - qm.y) / (2 * kTau),
                (qp.z - qm.z) / (2 * kTau)};
  const Quat w = dq * q.conjugate();
  return 2.0 * Vec3{w.x, w.y, w.z};
}

Vec3 velocity_fd(const MotionProfile& m, double t) {
  return (m.at(t + kTau).position - m.at(t - kTau).position) / (2 * kTau);
}

// Velocity of the origin and angular velocity agree with the pose at t (away from knots).
void check_consistent(const MotionProfile& m, double t) {
  INFO("t = " << t);
  const RigidState s = m.at(t);
  const Vec3 dv = s.velocity - velocity_fd(m, t);
  const Vec3 dw = s.angular_velocity - omega_fd(m, t);
  REQUIRE(norm(dv) < kFdTol);
  REQUIRE(norm(dw) < kFdTol);
}

bool near_knot(double t, const std::vector<double>& knots) {
  for (double k : knots)
    if (std::fabs(t - k) < 3 * kTau) return true;
  return false;
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST_CASE("Quat::angle: the rotation's angle, exact, and the same for q and -q", "[motion]") {
  // axis_angle(a, t).angle() must give t back: atan2 of |sin(t/2)| and |cos(t/2)| is exact to
  // rounding (1e-15 relative), also at 1e-8 rad where 2 acos(w) loses half its digits (w = 1 - 1e-17)
  for (double t : {0.0, 1e-8, 0.3, 1.0, 2.5, kPi}) {
    const Quat q = Quat::axis_angle({0.3, -1.0, 0.2}, t);
    CHECK(q.angle() == Approx(t).margin(1e-15).epsilon(1e-13));
    CHECK(Quat(-q.w, -q.x, -q.y, -q.z).angle() == Approx(t).margin(1e-15).epsilon(1e-13));
  }
  // A composed turn: 0.4 then 0.7 rad about the same axis is 1.1 rad; q q* is no turn
  const Quat a = Quat::axis_angle({0, 0, 1}, 0.4), b = Quat::axis_angle({0, 0, 1}, 0.7);
  CHECK((b * a).angle() == Approx(1.1).epsilon(1e-13));
  CHECK((a * a.conjugate()).angle() == Approx(0).margin(1e-15));
}

TEST_CASE("fixed motion: the pose, no velocity", "[motion]") {
  const Quat q = Quat::axis_angle({0, 1, 0}, 0.3);
  FixedMotion m({0.1, 0.2, 0.3}, q);
  const RigidState s = m.at(12.5);
  CHECK(s.position == Vec3{0.1, 0.2, 0.3});
  CHECK(s.orientation.w == Approx(q.w));
  CHECK(s.velocity == Vec3{});
  CHECK(s.angular_velocity == Vec3{});
  CHECK(m.max_speed() == 0);
}

TEST_CASE("waypoints, linear: knots, segments, holds", "[motion]") {
  const std::vector<double> t{0.0, 1.0, 3.0};
  const std::vector<Vec3> x{{0, 0, 0}, {0.01, 0, -0.02}, {0.01, 0.03, -0.02}};
  WaypointMotion m(t, x, {}, WaypointMotion::Interpolation::linear);
  for (std::size_t i = 0; i < t.size(); ++i) CHECK(m.at(t[i]).position == x[i]);  // exact at knots
  // Mid-segment: the average, and the segment slope as velocity (1 ulp of the arithmetic)
  CHECK(norm(m.at(2.0).position - Vec3{0.01, 0.015, -0.02}) < 1e-15);
  CHECK(norm(m.at(2.0).velocity - Vec3{0, 0.015, 0}) < 1e-15);
  CHECK(norm(m.at(1.0).velocity - Vec3{0, 0.015, 0}) < 1e-15);  // a knot takes the segment after it
  // Holds
  CHECK(m.at(-1).position == x[0]);
  CHECK(m.at(-1).velocity == Vec3{});
  CHECK(m.at(10).position == x[2]);
  CHECK(m.at(10).velocity == Vec3{});
  CHECK(m.max_speed() == Approx(std::hypot(0.01, 0.02)));  // segment 1 is the fastest
  const unsigned seed = 3u;
  std::mt19937_64 rng(seed);
  INFO("seed " << seed);
  std::uniform_real_distribution<double> U(-0.5, 3.5);
  for (int i = 0; i < 200; ++i) {
    const double tt = U(rng);
    if (!near_knot(tt, t)) check_consistent(m, tt);  // x''' = 0 inside segments: only rounding
  }
}

TEST_CASE("waypoints, cubic: C1 Hermite through the knots, exact derivative", "[motion]") {
  const std::vector<double> t{0.0, 0.5, 1.2, 2.0, 2.4};
  const std::vector<Vec3> x{{0, 0, 0}, {0.02, 0.01, 0}, {0.03, -0.01, 0.005}, {0.01, 0, 0.01}, {0, 0, 0}};
  const std::vector<double> ang{0, 0.2, 0.1, -0.3, 0};
  const Vec3 axis = normalized(Vec3{1, 1, 2}), pivot{0.01, -0.02, 0.03};
  WaypointMotion m(t, x, ang, WaypointMotion::Interpolation::cubic, axis, pivot);

  // Knots: the pivot is at T + pivot, the orientation is the knot angle
  for (std::size_t i = 0; i < t.size(); ++i) {
    const RigidState s = m.at(t[i]);
    INFO("knot " << i);
    CHECK(norm(s.to_world(pivot) - (x[i] + pivot)) < 1e-15);
    const Quat q = Quat::axis_angle(axis, ang[i]);
    CHECK(std::fabs(std::fabs(s.orientation.w * q.w + s.orientation.x * q.x + s.orientation.y * q.y +
                              s.orientation.z * q.z) - 1) < 1e-15);
  }
  // Catmull-Rom tangent at an interior knot (pivot speed = T'), zero at the ends
  const RigidState s1 = m.at(0.5);
  const Vec3 v_pivot = s1.velocity + cross(s1.angular_velocity, s1.orientation.rotate(pivot));
  CHECK(norm(v_pivot - (x[2] - x[0]) / (t[2] - t[0])) < 1e-14);
  CHECK(norm(s1.angular_velocity - (ang[2] - ang[0]) / (t[2] - t[0]) * axis) < 1e-14);
  CHECK(norm(m.at(0.0).velocity) == 0);
  CHECK(norm(m.at(2.4).velocity) == 0);
  // C1: the velocity is continuous across knots (difference over +-1e-9 s: |x''| 1e-9 <= 1e-7)
  for (double k : t) CHECK(norm(m.at(k + 1e-9).velocity - m.at(k - 1e-9).velocity) < 1e-7);

  // Velocity and angular velocity vs finite differences inside the segments
  const unsigned seed = 17u;
  std::mt19937_64 rng(seed);
  INFO("seed " << seed);
  std::uniform_real_distribution<double> U(-0.3, 2.7);
  double vmax = 0;
  for (int i = 0; i < 500; ++i) {
    const double tt = U(rng);
    vmax = std::max(vmax, norm(m.at(tt).velocity));
    if (!near_knot(tt, t)) check_consistent(m, tt);
  }
  CHECK(m.max_speed() >= vmax);            // an upper bound ...
  CHECK(m.max_speed() < 3 * vmax);         // ... not a wild one (componentwise maxima: <= sqrt(3) + pivot part)
}

TEST_CASE("waypoints: single-axis cubic max_speed is the exact maximum", "[motion]") {
  WaypointMotion m({0, 1, 2}, {{0, 0, 0}, {0, 0, -0.01}, {0, 0, -0.01}}, {}, WaypointMotion::Interpolation::cubic);
  double vmax = 0;
  for (int i = 0; i <= 200000; ++i) vmax = std::max(vmax, norm(m.at(2.0 * i / 200000).velocity));
  // Sampling at 1e-5 s resolution near the maximum (x'' = 0 there) loses < 1e-9 relative
  CHECK(m.max_speed() == Approx(vmax).epsilon(1e-8));
}

TEST_CASE("waypoints: angles without positions turn the wall about its pivot, the origin fixed", "[motion]") {
  // The docs mark positions_m optional: a rotation only. About the z axis through pivot (1, 0, 0), a
  // turn of theta moves the body origin to pivot + R(theta) (origin - pivot) = (1 - cos theta, -sin theta, 0).
  using I = WaypointMotion::Interpolation;
  WaypointMotion m({0, 2}, {}, {0, 1}, I::linear, {0, 0, 1}, {1, 0, 0});
  const RigidState s = m.at(1.0);  // theta = 0.5 rad, omega = 0.5 rad/s
  CHECK(s.position.x == Approx(1 - std::cos(0.5)).margin(1e-12));
  CHECK(s.position.y == Approx(-std::sin(0.5)).margin(1e-12));
  CHECK(s.position.z == Approx(0).margin(1e-12));
  CHECK(s.angular_velocity.z == Approx(0.5).epsilon(1e-12));
  CHECK_THROWS_WITH(WaypointMotion({0, 1}, {}, {}, I::linear), Catch::Contains("give `positions_m`, `angles_rad` or both"));
}

TEST_CASE("waypoints: bad input is refused", "[motion]") {
  using I = WaypointMotion::Interpolation;
  CHECK_THROWS_WITH(WaypointMotion({0, 1}, {{0, 0, 0}}, {}, I::linear), Catch::Contains("2 times but 1 positions"));
  CHECK_THROWS_WITH(WaypointMotion({0, 0}, {{0, 0, 0}, {1, 0, 0}}, {}, I::linear), Catch::Contains("increase"));
  CHECK_THROWS_WITH(WaypointMotion({0, 1}, {{0, 0, 0}, {1, 0, 0}}, {0.1}, I::linear), Catch::Contains("angles"));
  CHECK_THROWS_AS(WaypointMotion({}, {}, {}, I::linear), MotionError);
  CHECK_THROWS_WITH(WaypointMotion::parse_interpolation("spline", "punch"), Catch::Contains("punch"));
}

TEST_CASE("table: CSV waypoints and errors naming file:line", "[motion]") {
  const std::string good = write_file("tbl_good",
                                      "# punch stroke\n"
                                      "t_s, x_m, y_m, z_m, angle_rad\n"
                                      "0, 0, 0, 0.05, 0\n"
                                      "\n"
                                      "0.5, 0, 0, 0.01, 0.1\r\n"
                                      "1.0, 0, 0, 0.01, 0.1\n");
  TableMotion m(good, WaypointMotion::Interpolation::linear, {0, 0, 1});
  CHECK(m.times().size() == 3);
  CHECK(m.at(0.25).position.z == Approx(0.03));
  CHECK(m.at(0.25).velocity.z == Approx(-0.08));
  CHECK(m.at(0.25).angular_velocity.z == Approx(0.2));
  CHECK(m.at(5).position.z == Approx(0.01));

  const std::string bad = write_file("tbl_bad", "t_s,x_m,y_m,z_m\n0,0,0,0\n0.1,0,zero,0\n");
  CHECK_THROWS_WITH(TableMotion(bad, WaypointMotion::Interpolation::linear),
                    Catch::Contains(bad + ":3:") && Catch::Contains("zero"));
  const std::string cols = write_file("tbl_cols", "t_s,x_m,y_m,z_m\n0,0,0,0\n\n0.1,0,0\n");
  CHECK_THROWS_WITH(TableMotion::read(cols), Catch::Contains(cols + ":4:") && Catch::Contains("expected 4"));
  const std::string order = write_file("tbl_order", "t_s,x_m,y_m,z_m\n0,0,0,0\n0,0,0,1\n");
  CHECK_THROWS_WITH(TableMotion::read(order), Catch::Contains(order + ":3:") && Catch::Contains("increase"));
  const std::string header = write_file("tbl_header", "time,x,y,z\n0,0,0,0\n");
  CHECK_THROWS_WITH(TableMotion::read(header), Catch::Contains(header + ":1:") && Catch::Contains("header"));
  const std::string empty = write_file("tbl_empty", "t_s,x_m,y_m,z_m\n");
  CHECK_THROWS_WITH(TableMotion::read(empty), Catch::Contains("no rows"));
  CHECK_THROWS_WITH(TableMotion::read("/nonexistent/stroke.csv"), Catch::Contains("/nonexistent/stroke.csv"));
  for (const auto& f : {good, bad, cols, order, header, empty}) std::filesystem::remove(f);
}

TEST_CASE("oscillation: analytic position, velocity and rotation", "[motion]") {
  const Vec3 x0{0.0, 0.1, 0.2}, dir{0, 0, 2};  // direction is normalised
  const double A = 0.002, f = 3.0, ph = 0.4;
  OscillationMotion m(x0, dir, A, f, ph, {1, 0, 0}, {0, 0.01, 0}, 0.05, 0.1);
  const unsigned seed = 23u;
  std::mt19937_64 rng(seed);
  INFO("seed " << seed);
  std::uniform_real_distribution<double> U(0, 2);
  for (int i = 0; i < 200; ++i) {
    const double t = U(rng);
    const RigidState s = m.at(t);
    // The pivot (body point (0, 0.01, 0)) moves with the translation only
    const Vec3 T = x0 + A * std::sin(2 * kPi * f * t + ph) * Vec3{0, 0, 1};
    CHECK(norm(s.to_world({0, 0.01, 0}) - (T + Vec3{0, 0.01, 0})) < 1e-15);
    const double dtheta = 0.05 * 2 * kPi * f * std::cos(2 * kPi * f * t + 0.1);
    CHECK(norm(s.angular_velocity - Vec3{dtheta, 0, 0}) < 1e-15);
    // |T'''| = (2 pi f)^3 A = 13 m/s^3, |theta'''| = 335 rad/s^3: within the FD budget
    check_consistent(m, t);
  }
  CHECK(m.max_speed() == Approx(2 * kPi * f * (A + 0.05 * 0.01)));
  CHECK_THROWS_AS(OscillationMotion({}, {0, 0, 0}, 0.01, 1, 0), MotionError);
  CHECK_THROWS_AS(OscillationMotion({}, {1, 0, 0}, 0.01, -1, 0), MotionError);
}

TEST_CASE("expression: muparser in t, numerical velocity, errors with position", "[motion]") {
  ExpressionMotion m({"0.01*sin(2*_pi*t)", "0", "-0.002*t"}, "0.1*t^2");
  const unsigned seed = 31u;
  std::mt19937_64 rng(seed);
  INFO("seed " << seed);
  std::uniform_real_distribution<double> U(0, 3);
  for (int i = 0; i < 200; ++i) {
    const double t = U(rng);
    const RigidState s = m.at(t);
    // Same formula in double: a few ulps of 0.01
    CHECK(s.position.x == Approx(0.01 * std::sin(2 * kPi * t)).margin(1e-16));
    CHECK(s.position.z == Approx(-0.002 * t).margin(1e-17));
    // Velocity: 5-point difference, tau = 1e-5 s: truncation tau^4/30 |x^(5)| = 3e-23, rounding
    // 1.5 eps |x| / tau <= 3e-13 m/s, 1e-11 leaves a margin for muparser's own rounding
    CHECK(s.velocity.x == Approx(0.01 * 2 * kPi * std::cos(2 * kPi * t)).margin(1e-11));
    CHECK(s.velocity.z == Approx(-0.002).margin(1e-11));
    CHECK(s.angular_velocity.z == Approx(0.2 * t).margin(1e-10));  // |theta| <= 0.9: 9x larger rounding
    CHECK(s.orientation.w == Approx(std::cos(0.05 * t * t)).margin(1e-15));
  }
  // Sampled estimate over [0, 10] s of |v| = sqrt((0.02 pi cos)^2 + 0.002^2)
  CHECK(m.max_speed() == Approx(std::hypot(0.02 * kPi, 0.002)).epsilon(1e-6));

  // Errors: which component, the expression, muparser's message and the position
  try {
    ExpressionMotion bad({"0", "0.01*sin(2*_pi*t", "0"}, "0");
    FAIL("no error for an unbalanced parenthesis");
  } catch (const MotionError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK_THAT(msg, Catch::Contains("for y") && Catch::Contains("'0.01*sin(2*_pi*t'") &&
                        Catch::Contains("position"));
  }
  CHECK_THROWS_WITH(ExpressionMotion({"0", "0", "0"}, "speed*t"),
                    Catch::Contains("angle") && Catch::Contains("speed") && Catch::Contains("position 0"));
  CHECK_THROWS_WITH(ExpressionMotion({"1/t", "0", "0"}, "0"), Catch::Contains("not finite"));
}

TEST_CASE("expression: concurrent at() gives the serial values", "[motion][threads]") {
  ExpressionMotion m({"0.01*sin(2*_pi*t)", "0.003*cos(5*t)", "t"}, "0.2*sin(t)", {0, 1, 0}, {0.01, 0, 0});
  std::vector<double> ts(4000);
  for (std::size_t i = 0; i < ts.size(); ++i) ts[i] = 0.001 * i;
  std::vector<RigidState> ref(ts.size()), par(ts.size());
  for (std::size_t i = 0; i < ts.size(); ++i) ref[i] = m.at(ts[i]);
  auto run = [&](std::size_t b) { for (std::size_t i = b; i < ts.size(); i += 2) par[i] = m.at(ts[i]); };
  std::thread a(run, 0), b(run, 1);
  a.join();
  b.join();
  for (std::size_t i = 0; i < ts.size(); ++i) {
    REQUIRE(par[i].position == ref[i].position);
    REQUIRE(par[i].velocity == ref[i].velocity);
  }
  // Rotation about y through a pivot: consistent velocities (|x'''| <= 0.01 (2 pi)^3 = 2.5 m/s^3,
  // |theta'''| <= 0.2 rad/s^3: well inside the FD budget)
  for (double t : {0.1, 0.7, 2.3}) check_consistent(m, t);
}

TEST_CASE("make_motion: every kind from a MotionSpec", "[motion]") {
  MotionSpec s;
  CHECK(make_motion(s)->at(3).position == Vec3{});  // default: fixed identity

  s.positions_m = {{0.1, 0, 0}};
  s.angles_rad = {kPi / 2};
  s.pivot = {0.01, 0, 0};
  const RigidState fixed = make_motion(s)->at(0);
  CHECK(norm(fixed.to_world(s.pivot) - Vec3{0.11, 0, 0}) < 1e-15);  // rotated about the (moved) pivot

  s = MotionSpec{};
  s.kind = "waypoints";
  s.times_s = {0, 1};
  s.positions_m = {{0, 0, 0}, {0, 0, -0.01}};
  s.interpolation = "cubic";
  CHECK(make_motion(s)->at(0.5).position.z == Approx(-0.005));

  s.kind = "table";
  s.table_file = write_file("tbl_factory", "t_s,x_m,y_m,z_m\n0,0,0,0\n1,0.02,0,0\n");
  s.interpolation = "linear";
  CHECK(make_motion(s)->at(0.5).position.x == Approx(0.01));
  std::filesystem::remove(s.table_file);

  s = MotionSpec{};
  s.kind = "oscillation";
  s.amplitude_m = 0.001;
  s.frequency_hz = 10;
  s.origin_m = {0, 0, 0.05};
  CHECK(make_motion(s)->at(0.025).position.x == Approx(0.001));  // quarter period
  CHECK(make_motion(s)->at(0.025).position.z == Approx(0.05));

  s = MotionSpec{};
  s.kind = "expression";
  s.position_expr = {"0", "0", "-0.01*t"};
  CHECK(make_motion(s)->at(2).position.z == Approx(-0.02));

  s.kind = "servo";
  CHECK_THROWS_WITH(make_motion(s), Catch::Contains("engine"));
  s.kind = "wobble";
  CHECK_THROWS_WITH(make_motion(s), Catch::Contains("wobble"));
  s.kind = "waypoints";
  s.interpolation = "bezier";
  s.times_s = {0};
  s.positions_m = {{0, 0, 0}};
  CHECK_THROWS_WITH(make_motion(s), Catch::Contains("bezier"));
}
