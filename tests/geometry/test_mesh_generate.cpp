// Generated equipment meshes: each passes the check with no repair, has the analytic volume or area of
// its polygonal shape, the documented frame and normal side, and the committed STL files match them.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh_check.h"
#include "mesh_generate.h"
#include "mesh_io.h"

using namespace tiledem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Area of the inscribed regular n-gon over the circle's area: (n/2) r^2 sin(2 pi/n) / (pi r^2).
double ngon_factor(int n) { return n / (2 * kPi) * std::sin(2 * kPi / n); }
// Upper bound of 1 - ngon_factor(n): 1 - sin(x)/x <= x^2/6, x = 2 pi/n.
double ngon_deficit_bound(int n) { return std::pow(2 * kPi / n, 2) / 6; }

// Volumes of these meshes are sums of ~1000-3000 terms about the size of the volume, each rounded at
// 1e-16 relative, from coordinates rounded at 1e-16 relative: a relative error well below 1e-12.
constexpr double kRoundoff = 1e-12;

MeshReport check_only(TriMesh mesh, bool shell) {
  MeshCheckOptions opt;
  opt.shell = shell;
  opt.repair = false;  // any needed repair throws
  return check_and_repair(mesh, opt);
}

Vec3 normal_of(const TriMesh& m, const std::array<int, 3>& t) {
  return cross(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]]);
}
Vec3 centroid_of(const TriMesh& m, const std::array<int, 3>& t) {
  return (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
}
double radius_xy(const Vec3& p) { return std::hypot(p.x, p.y); }
// Same point to 1e-15 m (sums like 0.3 + 0.05 and 0.7 / 2 may differ in the last bit).
bool same_point(const Vec3& a, const Vec3& b) { return norm(a - b) <= 1e-15; }

// A revolved part's volume against the circle formula: polygonal exactly (to roundoff) and within the
// stated deficit bound of the round part.
void check_revolved_volume(const TriMesh& mesh, int n, double v_circle) {
  const MeshReport rep = check_only(mesh, false);
  CHECK(rep.volume_m3 == Approx(ngon_factor(n) * v_circle).epsilon(kRoundoff));
  const double deficit = (v_circle - rep.volume_m3) / v_circle;
  CHECK(deficit > 0);
  CHECK(deficit <= ngon_deficit_bound(n));
}

}  // namespace

TEST_CASE("every standard asset passes the check with no repair and stays small", "[mesh_generate]") {
  for (int segments : {0, 48, 400}) {  // defaults, coarse, fine
    for (const GeneratedAsset& a : standard_assets(segments)) {
      INFO(a.file << " with segments " << segments);
      CHECK(a.mesh.source == a.file);
      const MeshReport rep = check_only(a.mesh, a.shell);
      CHECK(rep.closed == !a.shell);
      CHECK(rep.components == 1);
      CHECK(rep.repairs.empty());
      if (rep.closed) CHECK(rep.volume_m3 > 0);
      CHECK(84 + 50 * a.mesh.triangles.size() < 1000000);  // binary STL under 1 MB
    }
  }
}

TEST_CASE("box_cavity: the die block with its pocket", "[mesh_generate]") {
  const BoxCavityParams p;
  const TriMesh m = box_cavity(p);
  const MeshReport rep = check_only(m, false);
  const double X = p.length_x_m + 2 * p.wall_m, Y = p.width_y_m + 2 * p.wall_m, Z = p.base_m + p.depth_m;
  CHECK(rep.volume_m3 == Approx(X * Y * Z - p.length_x_m * p.width_y_m * p.depth_m).epsilon(kRoundoff));
  // block surface + pocket walls (the pocket's floor replaces the opening's area)
  CHECK(rep.area_m2 == Approx(2 * (X * Y + X * Z + Y * Z) + 2 * (p.length_x_m + p.width_y_m) * p.depth_m).epsilon(kRoundoff));
  CHECK(same_point(rep.bbox_min_m, {-X / 2, -Y / 2, -p.base_m}));
  CHECK(same_point(rep.bbox_max_m, {X / 2, Y / 2, p.depth_m}));
  CHECK(m.triangles.size() == 28);
  // The pocket floor is at z = 0: the 4 floor corners
  int floor = 0;
  for (const Vec3& v : m.vertices) floor += v.z == 0 && std::fabs(v.x) == p.length_x_m / 2;
  CHECK(floor == 4);
  // a deeper pocket is a parameter
  BoxCavityParams deep = p;
  deep.depth_m = 0.06;
  CHECK(check_only(box_cavity(deep), false).bbox_max_m.z == 0.06);
}

// The block minus the pockets; the block's surface plus every pocket's walls.
void check_multi_cavity(const MultiCavityDieParams& p) {
  const MeshReport rep = check_only(multi_cavity_die(p), false);
  CHECK(rep.closed);
  CHECK(rep.components == 1);
  double top = 0, pockets = 0, walls = 0;
  for (const DiePocket& q : p.pockets) {
    top = std::max(top, q.depth_m);
    const double lx = q.x_hi_m - q.x_lo_m, ly = q.y_hi_m - q.y_lo_m;
    pockets += lx * ly * q.depth_m;
    walls += 2 * (lx + ly) * q.depth_m;
  }
  const double X = p.x_hi_m - p.x_lo_m, Y = p.y_hi_m - p.y_lo_m, Z = top + p.base_m;
  CHECK(rep.volume_m3 == Approx(X * Y * Z - pockets).epsilon(kRoundoff));
  CHECK(rep.area_m2 == Approx(2 * (X * Y + X * Z + Y * Z) + walls).epsilon(kRoundoff));
  CHECK(same_point(rep.bbox_min_m, {p.x_lo_m, p.y_lo_m, -p.base_m}));
  CHECK(same_point(rep.bbox_max_m, {p.x_hi_m, p.y_hi_m, top}));
}

TEST_CASE("multi_cavity_die: a block with several pockets, closed, volume and area exact", "[mesh_generate]") {
  const MultiCavityDieParams p;  // the 2 x 2 die of cases/press/multi_cavity_fill.yaml
  REQUIRE(p.pockets.size() == 4);
  check_multi_cavity(p);
  // Each pocket's floor at z = 0 (all 8 mm deep): 4 corners per pocket
  const TriMesh m = multi_cavity_die(p);
  int floor = 0;
  for (const Vec3& v : m.vertices) floor += v.z == 0;
  CHECK(floor == 16);
  // Staggered pockets of different depths: the grid lines of one pocket cross another's floor and walls
  MultiCavityDieParams s;
  s.pockets = {{-0.02, 0.0, -0.01, 0.0, 0.008}, {0.005, 0.02, -0.005, 0.012, 0.004}, {-0.015, -0.002, 0.004, 0.015, 0.006}};
  check_multi_cavity(s);
  // One pocket is box_cavity
  MultiCavityDieParams one;
  one.pockets = {{-0.015, 0.015, -0.01, 0.01, 0.008}};
  BoxCavityParams box;
  box.length_x_m = 0.03, box.width_y_m = 0.02, box.depth_m = 0.008, box.wall_m = 0.045, box.base_m = 0.005;
  CHECK(check_only(multi_cavity_die(one), false).volume_m3 == Approx(check_only(box_cavity(box), false).volume_m3).epsilon(kRoundoff));
  // Refused: overlapping, touching, outside the block, empty, no pockets
  MultiCavityDieParams bad = p;
  bad.pockets[1].y_lo_m = -0.002;  // overlaps pockets[0]
  CHECK_THROWS_WITH(multi_cavity_die(bad), Catch::Contains("pockets[1] overlaps or touches pockets[0]"));
  bad = p;
  bad.pockets[2].x_lo_m = -0.0015;  // touches pockets[0] (no web)
  CHECK_THROWS_WITH(multi_cavity_die(bad), Catch::Contains("pockets[2] overlaps or touches pockets[0]"));
  bad = p;
  bad.pockets[3].x_hi_m = 0.060;  // reaches the block's side
  CHECK_THROWS_WITH(multi_cavity_die(bad), Catch::Contains("pockets[3] does not lie inside the block"));
  bad = p;
  bad.pockets[0].y_hi_m = bad.pockets[0].y_lo_m;
  CHECK_THROWS_WITH(multi_cavity_die(bad), Catch::Contains("pockets[0] y_hi_m - y_lo_m"));
  bad = p;
  bad.pockets.clear();
  CHECK_THROWS_AS(multi_cavity_die(bad), std::invalid_argument);
}

TEST_CASE("cylinder_die and punch: volumes, frame and fit", "[mesh_generate]") {
  const CylinderDieParams die;
  const double r = die.inner_diameter_m / 2, R = r + die.wall_m;
  const TriMesh cup = cylinder_die(die);
  CHECK(cup.triangles.size() == std::size_t(8 * die.segments));
  // wall ring pi (R^2 - r^2) h over the depth plus the base disc pi R^2 base
  check_revolved_volume(cup, die.segments, kPi * ((R * R - r * r) * die.depth_m + R * R * die.base_m));
  const MeshReport rep = check_only(cup, false);
  CHECK(rep.bbox_min_m.z == -die.base_m);
  CHECK(rep.bbox_max_m.z == die.depth_m);
  CHECK(rep.bbox_max_m.x == Approx(R).epsilon(1e-15));  // vertex at angle 0 lies on the circle

  const PunchParams pp;
  const TriMesh pun = punch(die, pp);
  const double rp = r - pp.radial_clearance_m;
  check_revolved_volume(pun, die.segments, kPi * rp * rp * pp.length_m);
  // every punch vertex lies inside the bore polygon's inradius: it fits at any rotation
  for (const Vec3& v : pun.vertices) CHECK(radius_xy(v) < r * std::cos(kPi / die.segments));
  CHECK(check_only(pun, false).bbox_min_m.z == 0);

  // a clearance smaller than the polygon's flat inset r (1 - cos(pi/n)) = 7.5 um is refused
  PunchParams tight;
  tight.radial_clearance_m = 5e-6;
  CHECK_THROWS_AS(punch(die, tight), std::invalid_argument);
  CylinderDieParams bad = die;
  bad.segments = 2;
  CHECK_THROWS_AS(cylinder_die(bad), std::invalid_argument);
  bad = die;
  bad.depth_m = -0.01;
  CHECK_THROWS_WITH(cylinder_die(bad), Catch::Contains("depth_m"));
}

TEST_CASE("feed_shoe: four walls, normals into the shoe", "[mesh_generate]") {
  const FeedShoeParams p;
  const TriMesh m = feed_shoe(p);
  const MeshReport rep = check_only(m, true);
  CHECK(rep.border_edges == 8);  // the top and bottom rims
  CHECK(rep.area_m2 == Approx(2 * (p.length_x_m + p.width_y_m) * p.height_m).epsilon(kRoundoff));
  CHECK(rep.bbox_min_m == Vec3{-p.length_x_m / 2, -p.width_y_m / 2, 0});
  CHECK(rep.bbox_max_m == Vec3{p.length_x_m / 2, p.width_y_m / 2, p.height_m});
  for (const auto& t : m.triangles) {
    const Vec3 c = centroid_of(m, t);
    CHECK(dot(normal_of(m, t), Vec3{c.x, c.y, 0}) < 0);
  }
}

TEST_CASE("funnel: conical shell with outlet tube, normals towards the axis", "[mesh_generate]") {
  const FunnelParams p;
  const TriMesh m = funnel(p);
  const MeshReport rep = check_only(m, true);
  const int n = p.segments;
  CHECK(rep.border_edges == std::size_t(2 * n));  // rim and outlet
  // polygonal area: n trapezoids of parallel chords 2 x sin(pi/n) at distance sqrt(h^2 + ((R - r)
  // cos(pi/n))^2), and n rectangles for the tube
  const double R = p.top_diameter_m / 2, r = p.outlet_diameter_m / 2;
  const double chord_R = 2 * R * std::sin(kPi / n), chord_r = 2 * r * std::sin(kPi / n);
  const double slant = std::hypot(p.cone_height_m, (R - r) * std::cos(kPi / n));
  CHECK(rep.area_m2 == Approx(n * 0.5 * (chord_R + chord_r) * slant + n * chord_r * p.outlet_length_m).epsilon(kRoundoff));
  CHECK(rep.bbox_min_m.z == 0);
  CHECK(rep.bbox_max_m.z == Approx(p.outlet_length_m + p.cone_height_m).epsilon(1e-15));
  for (const auto& t : m.triangles) {
    const Vec3 c = centroid_of(m, t), nrm = normal_of(m, t);
    CHECK(dot(nrm, Vec3{c.x, c.y, 0}) < 0);
    if (c.z > p.outlet_length_m) CHECK(nrm.z > 0);  // the cone faces up, into the funnel
  }
  FunnelParams inverted = p;
  inverted.outlet_diameter_m = 0.2;
  CHECK_THROWS_AS(funnel(inverted), std::invalid_argument);
}

TEST_CASE("ball valve: tube body and a disc gate that clears the bore at any angle", "[mesh_generate]") {
  const BallValveParams p;
  const int n = p.segments;
  const double r = p.bore_diameter_m / 2, R = r + p.wall_m;
  check_revolved_volume(ball_valve_body(p), n, kPi * (R * R - r * r) * p.length_m);
  const double rg = ball_valve_gate_radius(p), h = p.gate_thickness_m / 2;
  // the disc's farthest point from its centre is gate_clearance_m inside the bore's inradius
  CHECK(std::sqrt(rg * rg + h * h) == Approx(r * std::cos(kPi / n) - p.gate_clearance_m).epsilon(1e-14));
  const TriMesh gate = ball_valve_gate(p);
  check_revolved_volume(gate, n, kPi * rg * rg * p.gate_thickness_m);
  // turned by any angle about x and placed mid-tube, the gate stays inside the bore
  for (double angle : {0.0, 0.3, kPi / 4, kPi / 2}) {
    const Quat q = Quat::axis_angle({1, 0, 0}, angle);
    for (const Vec3& v : gate.vertices) CHECK(radius_xy(q.rotate(v)) <= r * std::cos(kPi / n) - p.gate_clearance_m + 1e-15);
  }
}

TEST_CASE("hatch and flat plate", "[mesh_generate]") {
  const HatchParams hp;
  const TriMesh h = hatch(hp);
  const MeshReport hr = check_only(h, true);
  CHECK(hr.area_m2 == Approx(hp.side_m * hp.side_m).epsilon(kRoundoff));
  CHECK(hr.border_edges == std::size_t(4 * hp.divisions));
  CHECK(h.triangles.size() == std::size_t(2 * hp.divisions * hp.divisions));
  for (const auto& t : h.triangles) CHECK(normal_of(h, t).z > 0);

  const FlatPlateParams pp;
  const MeshReport pr = check_only(flat_plate(pp), false);
  CHECK(pr.volume_m3 == Approx(pp.length_x_m * pp.width_y_m * pp.thickness_m).epsilon(kRoundoff));
  CHECK(pr.bbox_max_m.z == 0);
  CHECK(pr.bbox_min_m.z == -pp.thickness_m);
}

TEST_CASE("annular shear cell: trough volume, lid volume and clearance", "[mesh_generate]") {
  const ShearCellParams p;
  const double a = p.inner_radius_m, b = p.outer_radius_m, w = p.wall_m, d = p.depth_m;
  const double outer2 = (b + w) * (b + w), inner2 = (a - w) * (a - w);
  check_revolved_volume(annular_shear_cell_base(p), p.segments,
                        kPi * ((outer2 - inner2) * p.base_m + (outer2 - b * b) * d + (a * a - inner2) * d));

  // Lid: plate pi (B^2 - A^2) t plus vanes, each a sector delta wide: (delta/2) (B^2 - A^2) h. Every
  // sector of the lid is at most 2 pi/segments wide, so the polygonal deficit obeys the same bound.
  const TriMesh lid = annular_shear_cell_lid(p);
  const MeshReport rep = check_only(lid, false);
  const double A = a + p.lid_clearance_m, B = b - p.lid_clearance_m, delta = shear_cell_vane_angle(p);
  const double v_circle = kPi * (B * B - A * A) * p.lid_thickness_m + p.vanes * delta / 2 * (B * B - A * A) * p.vane_height_m;
  const double deficit = (v_circle - rep.volume_m3) / v_circle;
  CHECK(deficit > 0);
  CHECK(deficit <= ngon_deficit_bound(p.segments));
  CHECK(rep.bbox_min_m.z == -p.vane_height_m);
  CHECK(rep.bbox_max_m.z == p.lid_thickness_m);
  // the vane thickness at mid radius is as asked
  CHECK(delta * 0.5 * (a + b) == Approx(p.vane_thickness_m).epsilon(1e-15));
  // lid radii from A to B (1e-15: cos/sin rounding), clear of both polygonal walls at any rotation
  for (const Vec3& v : lid.vertices) {
    CHECK(radius_xy(v) >= A - 1e-15);
    CHECK(radius_xy(v) <= B + 1e-15);
    CHECK(radius_xy(v) < b * std::cos(kPi / p.segments));
  }
  // vane count: the vertices at the vane tips, z = -h, come in groups per vane; each vane has 2
  // rays x 2 radii at its sides plus 2 per inner ray
  int tips = 0;
  for (const Vec3& v : lid.vertices) tips += v.z == -p.vane_height_m;
  CHECK(tips % p.vanes == 0);
  CHECK(tips >= 4 * p.vanes);

  // Wall friction plate: the annulus a - w/2 .. b + w/2, base_m thick, top face at z = 0
  const double pa = a - w / 2, pb = b + w / 2;
  check_revolved_volume(shear_cell_wall_plate(p), p.segments, kPi * (pb * pb - pa * pa) * p.base_m);
  CHECK(check_only(shear_cell_wall_plate(p), false).bbox_max_m.z == 0);

  ShearCellParams tight = p;
  tight.lid_clearance_m = 1e-6;
  CHECK_THROWS_AS(annular_shear_cell_lid(tight), std::invalid_argument);
}

TEST_CASE("the committed assets in assets/meshes are the generator's output", "[mesh_generate][assets]") {
  // Regenerate with: tiledem-meshgen assets/meshes
  for (const GeneratedAsset& a : standard_assets()) {
    INFO(a.file);
    const std::string path = std::string(TILEDEM_SOURCE_DIR) + "/assets/meshes/" + a.file;
    REQUIRE(std::filesystem::exists(path));
    CHECK(std::filesystem::file_size(path) == 84 + 50 * a.mesh.triangles.size());
    TriMesh loaded = load_mesh(path);
    REQUIRE(loaded.triangles.size() == a.mesh.triangles.size());
    CHECK(loaded.vertices.size() == a.mesh.vertices.size());
    // corner by corner, to float32 rounding: coordinates below 1 m (the tile die reaches 0.52 m) have
    // a float spacing of at most 2^-24 m = 6e-8 m, so rounding moves them by at most 3e-8 m
    double worst = 0;
    for (std::size_t t = 0; t < loaded.triangles.size(); ++t)
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, norm(loaded.vertices[loaded.triangles[t][k]] - a.mesh.vertices[a.mesh.triangles[t][k]]));
    CHECK(worst <= 3e-8 * std::sqrt(3.0));
    // and the float-rounded file still needs no repair
    MeshCheckOptions opt;
    opt.shell = a.shell;
    opt.repair = false;
    CHECK_NOTHROW(check_and_repair(loaded, opt));
  }
}
