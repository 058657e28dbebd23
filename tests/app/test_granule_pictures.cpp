// The granule pictures (src/app/granule_picture.h) and the `granule_pictures` observer: a disc covers
// its true area in pixels, a granule is drawn at its true radius in the colour of its diameter on the
// viridis colormap, a nearer granule covers a farther one, a mesh wall's outline lies where the wall
// is (at its pose) and its coplanar triangles' shared edges are not drawn, bad keys are refused
// naming the key, and a run writes the PNG series framed pixel for pixel.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "case_file.h"
#include "granule_picture.h"
#include "plot.h"
#include "runner.h"
#include "test_files.h"
#include "test_run.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

Particles granules(const std::vector<std::pair<Vec3, double>>& centre_radius) {
  Particles p;
  for (const auto& [x, r] : centre_radius) {
    p.x.push_back(x), p.v.push_back({}), p.w.push_back({}), p.f.push_back({}), p.t.push_back({});
    p.radius.push_back(r), p.inv_mass.push_back(1), p.inv_inertia.push_back(1), p.material.push_back(0);
    p.size_class.push_back(0), p.id.push_back(static_cast<std::int64_t>(p.id.size()));
  }
  return p;
}

bool same(Rgb a, Rgb b, double tol = 1e-6) {
  return std::fabs(a.r - b.r) < tol && std::fabs(a.g - b.g) < tol && std::fabs(a.b - b.b) < tol;
}
bool white(Rgb a) { return same(a, {1, 1, 1}); }

// A plan view of the 20 x 20 mm square [-10, 10]^2 mm (z in [-10, 10] mm) at 400 pixels: 0.05 mm a pixel.
PictureSpec plan_spec() {
  PictureSpec s;
  s.axis = ViewAxis::plan_z;
  s.lo = {-0.01, -0.01, -0.01}, s.hi = {0.01, 0.01, 0.01};
  s.width_px = 400;
  s.d_lo_m = 0.001, s.d_hi_m = 0.003;
  return s;
}

}  // namespace

TEST_CASE("an anti-aliased disc covers its true area in pixels", "[pictures]") {
  // Black on white: each pixel's darkness is the disc's coverage of it. The linear ramp over one pixel
  // at the edge integrates to pi r^2 + pi/12 (the ramp's first moment, r-independent); what is left is
  // the sampling of the ramp on the pixel lattice, a fraction of a pixel for these radii (measured:
  // 0.01 to 0.08 px^2 for r = 3.3 to 41.7 px), so 0.3 px^2 of tolerance. A disc drawn as whole pixels (coverage 0 or 1) misses
  // this by several pixels (the lattice-point error of the Gauss circle problem, ~r^(2/3)).
  for (double r : {3.3, 7.5, 20.0, 41.7}) {
    Raster ras(100, 100, {1, 1, 1});
    draw_disc(ras, 50.3, 49.6, r, {0, 0, 0}, {0, 0, 0}, 0);
    double covered = 0;
    for (int j = 0; j < 100; ++j)
      for (int i = 0; i < 100; ++i) covered += 1 - ras.at(i, j).r;
    INFO("r = " << r << " px");
    CHECK(covered == Approx(kPi * r * r + kPi / 12).margin(0.3));
  }
}

TEST_CASE("a granule is drawn at its true radius, in the colour of its diameter", "[pictures]") {
  CHECK(hex(viridis(0)) == "#440154");
  CHECK(hex(viridis(1)) == "#fde725");
  CHECK(same(viridis(0.5), Rgb{(0x26 + 0x1f) / 510.0, (0x82 + 0x9e) / 510.0, (0x8e + 0x89) / 510.0}));
  // A granule of diameter 2.5 mm (t = 0.75 on the range 1-3 mm) centred at (1, -2) mm: 25 pixels of radius
  const Particles p = granules({{{0.001, -0.002, 0}, 0.00125}});
  const PictureRaster pic = render_picture(p, {}, plan_spec(), {});
  REQUIRE(pic.frame.w == 400);
  REQUIRE(pic.frame.h == 400);
  CHECK(pic.granules_drawn == 1);
  const int ci = 220, cj = 240;  // the centre's pixel: (1 + 10) mm / 0.05 mm across, (10 + 2) mm / 0.05 mm down
  CHECK(same(pic.raster.at(ci, cj), viridis(0.75)));
  // Along the row through the centre, the pixels not left white span the diameter, 50 pixels, within
  // the one-pixel ramp on each side
  int first = -1, last = -1;
  for (int i = 0; i < 400; ++i)
    if (!white(pic.raster.at(i, cj))) last = i, first = first < 0 ? i : first;
  CHECK(last - first + 1 >= 49);
  CHECK(last - first + 1 <= 52);
  CHECK(std::abs((first + last + 1) / 2.0 - 220) <= 0.5);
  // The rim is darker than the inside, the outside white
  const Rgb rim = pic.raster.at(first + 1, cj);
  CHECK(rim.r + rim.g + rim.b < 0.8 * (viridis(0.75).r + viridis(0.75).g + viridis(0.75).b));
  CHECK(white(pic.raster.at(ci, cj - 30)));
  // A granule outside the region is not drawn
  CHECK(render_picture(granules({{{0.02, 0, 0}, 0.001}}), {}, plan_spec(), {}).granules_drawn == 0);
}

TEST_CASE("painter's order: a nearer granule covers a farther one, whatever their order", "[pictures]") {
  // Two granules at the same (x, y), the small one (1 mm, colour t = 0) above the large one (3 mm, t =
  // 1). Seen from above the small one covers the centre; from the side (looking along y, x across) they
  // stand apart.
  for (bool small_first : {true, false}) {
    std::vector<std::pair<Vec3, double>> g{{{0, 0, 0.004}, 0.0005}, {{0, 0, 0}, 0.0015}};
    if (!small_first) std::swap(g[0], g[1]);
    const Particles p = granules(g);
    const PictureRaster plan = render_picture(p, {}, plan_spec(), {});
    INFO("small granule first: " << small_first);
    CHECK(same(plan.raster.at(200, 200), viridis(0)));
    CHECK(same(plan.raster.at(200 + 20, 200), viridis(1)));  // 1 mm out: only the large one
    // Looking up from below would show the large one: the side view along y with the small one moved
    // nearer (smaller y) than the large one, both at z = 0
    std::vector<std::pair<Vec3, double>> s{{{0, -0.004, 0}, 0.0005}, {{0, 0, 0}, 0.0015}};
    if (!small_first) std::swap(s[0], s[1]);
    PictureSpec side = plan_spec();
    side.axis = ViewAxis::side_y;
    const PictureRaster sv = render_picture(granules(s), {}, side, {});
    CHECK(same(sv.raster.at(200, 200), viridis(0)));
  }
}

TEST_CASE("a mesh wall's outline is drawn where the wall is, at its pose, without its flat faces' diagonals", "[pictures]") {
  // An open box [-6, 6] x [-4, 4] x [-2, 6] mm moved by +2 mm along x: seen from above its outline is the
  // rectangle x = -4 and 8 mm, y = -4 and 4 mm; the floor's two triangles share a diagonal that must not
  // show (coplanar: no feature edge, no silhouette).
  RigidState pose;
  pose.position = {0.002, 0, 0};
  const SurfaceMesh box = to_world(box_surface("box", {-0.006, -0.004, -0.002}, {0.006, 0.004, 0.006}, true), pose);
  PictureSpec s = plan_spec();
  const PictureRaster pic = render_picture(Particles{}, {box}, s, {{0, 0, 0}});
  auto px = [&](double x_mm, double y_mm) {
    return pic.raster.at(static_cast<int>(std::floor(pic.frame.i_of(x_mm * 1e-3))), static_cast<int>(std::floor(pic.frame.j_of(y_mm * 1e-3))));
  };
  auto dark = [](Rgb c) { return c.r + c.g + c.b < 1.5; };
  for (double y : {-3.0, -1.0, 0.5, 2.0, 3.5}) CHECK(dark(px(-4.0 + 0.01, y)));
  for (double y : {-3.0, -1.0, 0.5, 2.0, 3.5}) CHECK(dark(px(8.0 - 0.01, y)));
  for (double x : {-3.0, 0.0, 2.0, 5.0, 7.5}) CHECK(dark(px(x, 4.0 - 0.01)));
  for (double x : {-3.0, 0.0, 2.0, 5.0, 7.5}) CHECK(dark(px(x, -4.0 + 0.01)));
  // Inside the floor, on its diagonal from (-4, -4) to (8, 4) mm and off it: white
  for (double t : {0.25, 0.5, 0.75}) CHECK(white(px(-4 + 12 * t, -4 + 8 * t)));
  CHECK(white(px(2, 1)));
  // Outside the box: white (where the unmoved box would have its edge, x = -6 mm)
  CHECK(white(px(-6, 0)));
  // From the side (along y): the rectangle x = -4 and 8 mm, z = -2 and 6 mm
  s.axis = ViewAxis::side_y;
  const PictureRaster side = render_picture(Particles{}, {box}, s, {{0, 0, 0}});
  auto spx = [&](double x_mm, double z_mm) {
    return side.raster.at(static_cast<int>(std::floor(side.frame.i_of(x_mm * 1e-3))), static_cast<int>(std::floor(side.frame.j_of(z_mm * 1e-3))));
  };
  CHECK(dark(spx(-4 + 0.01, 2)));
  CHECK(dark(spx(8 - 0.01, 2)));
  CHECK(dark(spx(2, -2 + 0.01)));
  CHECK(dark(spx(2, 6 - 0.01)));
  CHECK(white(spx(2, 2)));
  // Feature edges of the box: its 12 edges less the open top's 4 are boundary or 90-degree edges
  CHECK(outline_segments(box, ViewAxis::plan_z).size() >= 8);
}

TEST_CASE("a wall cut by a vertical plane: the segments lie on its faces and add up to its outline", "[pictures]") {
  // The open box [-6, 6] x [-4, 4] x [-2, 6] mm moved by +2 mm along x, cut by y = 1 mm: the walls
  // x = -4 and 8 mm (8 mm tall each) and the floor z = -2 mm (12 mm long), no top: 28 mm of line. A plane
  // beside the box (y = 5 mm) cuts nothing. Each segment lies on one face, to round-off.
  RigidState pose;
  pose.position = {0.002, 0, 0};
  const SurfaceMesh box = to_world(box_surface("box", {-0.006, -0.004, -0.002}, {0.006, 0.004, 0.006}, true), pose);
  const auto cut = section_segments(box, 0.001);
  REQUIRE(!cut.empty());
  double length = 0;
  for (const auto& e : cut) {
    length += std::hypot(e[2] - e[0], e[3] - e[1]);
    const bool left = std::fabs(e[0] + 0.004) < 1e-12 && std::fabs(e[2] + 0.004) < 1e-12;
    const bool right = std::fabs(e[0] - 0.008) < 1e-12 && std::fabs(e[2] - 0.008) < 1e-12;
    const bool floor = std::fabs(e[1] + 0.002) < 1e-12 && std::fabs(e[3] + 0.002) < 1e-12;
    CHECK((left || right || floor));
  }
  CHECK(length == Approx(0.028).epsilon(1e-9));
  CHECK(section_segments(box, 0.005).empty());
  // One slanted triangle (0, -1, 0), (0, 1, 2), (1, 1, 0) mm cut by y = 0: its first edge is crossed
  // half way, at (x, z) = (0, 1) mm, its third half way too, at (0.5, 0) mm; the second lies at y = 1
  SurfaceMesh tri;
  tri.vertices = {{0, -0.001, 0}, {0, 0.001, 0.002}, {0.001, 0.001, 0}};
  tri.triangles = {{0, 1, 2}};
  const auto t = section_segments(tri, 0.0);
  REQUIRE(t.size() == 1);
  CHECK(t[0][0] == Approx(0).margin(1e-15));
  CHECK(t[0][1] == Approx(0.001));
  CHECK(t[0][2] == Approx(0.0005));
  CHECK(t[0][3] == Approx(0).margin(1e-15));
}

namespace {

std::string box_case(const std::string& observer, const std::string& output = "output: {dir: unused}\n") {
  return R"(materials:
  - {name: granule, density_kg_m3: 1650}
  - {name: steel}
pairs:
  - {materials: [granule, granule], kn_N_m: 2000, restitution: 0.5, friction: 0.5}
  - {materials: [granule, steel], kn_N_m: 2000, restitution: 0.5, friction: 0.3}
contact: {rolling: none}
sieve: {sizes_m: [0.0006, 0.0008], passing_percent: [0, 100]}
sources:
  - {name: feed, material: granule, lo_m: [0.0004, 0.0004, 0.0004], hi_m: [0.0056, 0.0056, 0.004], count: 120, packing_fraction: 0.3, seed: 5}
walls:
  - {name: box, kind: box, material: steel, lo_m: [0, 0, 0], hi_m: [0.006, 0.006, 0.012], open_top: true}
stages:
  - {name: fill, kind: fill, sources: [feed], max_duration_s: 0.03}
  - {name: settle, kind: settle, duration_s: 0.02}
time_step: {safety: 0.1}
domain: {lo_m: [-0.001, -0.001, -0.001], hi_m: [0.007, 0.007, 0.013]}
)" + output + observer;
}

}  // namespace

TEST_CASE("granule_pictures refuses bad keys, naming them", "[pictures]") {
  auto load = [](const std::string& obs) {
    return load_case_from_string(box_case("observers:\n  - {kind: granule_pictures, " + obs + "}\n"), "bad.yaml", TILEDEM_SOURCE_DIR);
  };
  CHECK_NOTHROW(load("every_s: 0.01"));
  CHECK_THROWS_WITH(load("lo_m: [0, 0, 0]"), Catch::Contains("observers[0].hi_m") && Catch::Contains("both lo_m and hi_m"));
  CHECK_THROWS_WITH(load("lo_m: [0, 0, 0], hi_m: [0.01, 0, 0.01]"), Catch::Contains("observers[0].hi_m") && Catch::Contains("region is empty"));
  CHECK_THROWS_WITH(load("views: [plan, top]"), Catch::Contains("observers[0].views"));
  CHECK_THROWS_WITH(load("views: [plan, plan]"), Catch::Contains("observers[0].views") && Catch::Contains("listed twice"));
  CHECK_THROWS_WITH(load("width_px: 50"), Catch::Contains("observers[0].width_px"));
  CHECK_THROWS_WITH(load("diameter_range_m: [0.002, 0.001]"), Catch::Contains("observers[0].diameter_range_m") && Catch::Contains("lo < hi"));
  CHECK_THROWS_WITH(load("feature_angle_deg: 0"), Catch::Contains("observers[0].feature_angle_deg"));
  CHECK_THROWS_WITH(load("prefix: ../x"), Catch::Contains("observers[0].prefix") && Catch::Contains("letters, digits"));
}

TEST_CASE("granule_pictures: a run writes the plan and side series, framed pixel for pixel", "[pictures][observer]") {
  if (!gnuplot_available()) {
    WARN("gnuplot is not installed: the pictures are not drawn");
    return;
  }
  const fs::path out = fs::path(TILEDEM_BINARY_DIR) / "test_out" / "granule_pictures_observer";
  fs::remove_all(out);
  std::ostringstream log;
  test::OneThread one;
  Runner r(load_case_from_string(box_case("observers:\n  - {kind: granule_pictures, every_s: 0.02, width_px: 300}\n"), "box.yaml",
                                 TILEDEM_SOURCE_DIR),
           test::quiet_run_options(out, log, true));
  const RunResult res = r.run();
  INFO(log.str());
  REQUIRE(res.status == RunStatus::completed);
  CHECK(log.str().find("no granule pictures") == std::string::npos);
  // Frames: the start, t = 0.02 and 0.04 s, the two stage ends (the fill ends when its granules are in,
  // before 0.03 s): at least four, each in both views
  int plan = 0, side = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    plan += file_name_matches(n, "granules_plan_######.png");
    side += file_name_matches(n, "granules_side_y_######.png");
  }
  CHECK(plan >= 4);
  CHECK(plan == side);
  // The PNG's size is the drawing's (the region: the box, 6 x 6 x 12 mm, with 0.6 mm added on every
  // side, at 300 pixels along its longer side) and the fixed margins of the frame: 90 + 190 across,
  // 84 + 64 down
  std::ifstream png(out / "granules_side_y_000000.png", std::ios::binary);
  unsigned char head[24] = {};
  png.read(reinterpret_cast<char*>(head), 24);
  REQUIRE(png.gcount() == 24);
  auto be32 = [&](int k) { return (head[k] << 24) | (head[k + 1] << 16) | (head[k + 2] << 8) | head[k + 3]; };
  const double px = 0.0132 / 300;
  CHECK(be32(16) == static_cast<int>(std::lround(0.0072 / px)) + 90 + 190);
  CHECK(be32(20) == 300 + 84 + 64);
}

TEST_CASE("granule_pictures: a run stopped at a checkpoint and restarted draws the same series", "[pictures][restart]") {
  if (!gnuplot_available()) {
    WARN("gnuplot is not installed: the pictures are not drawn");
    return;
  }
  test::OneThread one;
  const CaseConfig cfg = load_case_from_string(
      box_case("observers:\n  - {kind: granule_pictures, every_s: 0.02, width_px: 200, views: [plan]}\n",
               "output: {dir: unused, checkpoint_every_s: 0.01}\n"),
      "box.yaml", TILEDEM_SOURCE_DIR);
  const fs::path a = fs::path(TILEDEM_BINARY_DIR) / "test_out" / "granule_pictures_whole";
  const fs::path b = fs::path(TILEDEM_BINARY_DIR) / "test_out" / "granule_pictures_restarted";
  fs::remove_all(a), fs::remove_all(b);
  std::ostringstream log;
  REQUIRE(Runner(cfg, test::quiet_run_options(a, log, true)).run().status == RunStatus::completed);
  RunOptions stop = test::quiet_run_options(b, log, true);
  stop.stop_after_checkpoints = 3;  // t = 0.03 s: after the frame at 0.02 s, before the one at 0.04 s
  REQUIRE(Runner(cfg, stop).run().status == RunStatus::stopped);
  // A frame that the stopped run wrote after its checkpoint would be written again: plant a stale one
  std::ofstream(b / "granules_plan_000099.png") << "stale";
  RunOptions again = test::quiet_run_options(b, log, true);
  again.restart = true;
  REQUIRE(Runner(cfg, again).run().status == RunStatus::completed);
  INFO(log.str());
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(a))
    if (file_name_matches(e.path().filename().string(), "granules_plan_######.png")) names.push_back(e.path().filename().string());
  CHECK(names.size() >= 4);
  for (const std::string& n : names) {
    INFO(n);
    CHECK(test::slurp(a / n) == test::slurp(b / n));
  }
  CHECK_FALSE(fs::exists(b / "granules_plan_000099.png"));
}
