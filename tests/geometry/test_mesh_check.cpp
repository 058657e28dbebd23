// check_and_repair: every defect, built in the test, gives its repair (counted) or its clear refusal
// (file name, defect, count and place).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "mesh_check.h"

using namespace tiledem;

namespace {

// Unit cube [0,1]^3 + offset: corner k = (k&1, k>>1&1, k>>2&1), triangles counter-clockwise from outside.
TriMesh cube(const std::string& source, const Vec3& offset = {}, double size = 1) {
  TriMesh m;
  m.source = source;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(offset + size * Vec3{double(k & 1), double(k >> 1 & 1), double(k >> 2 & 1)});
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

// Append b's vertices and triangles to a.
void merge(TriMesh& a, const TriMesh& b) {
  const int off = int(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
}

// Signed volume by the divergence theorem, computed here independently of the code under test.
double signed_volume(const TriMesh& m) {
  double six_v = 0;
  for (const auto& t : m.triangles) six_v += dot(m.vertices[t[0]], cross(m.vertices[t[1]], m.vertices[t[2]]));
  return six_v / 6;
}

template <class F>
std::string mesh_error(F f) {
  try {
    f();
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

// The point of "first near (x, y, z) m" in a message; REQUIREs that there is one.
Vec3 location_in(const std::string& msg) {
  std::smatch m;
  const std::regex re(R"(first near \(([-0-9.e+]+), ([-0-9.e+]+), ([-0-9.e+]+)\) m)");
  REQUIRE(std::regex_search(msg, m, re));
  return {std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

bool contains(const std::vector<std::string>& lines, const std::string& part) {
  for (const auto& l : lines)
    if (l.find(part) != std::string::npos) return true;
  return false;
}

// Tolerance for volumes and areas of unit-size meshes: a few roundings of sums of O(1) terms.
constexpr double kTight = 1e-12;

}  // namespace

TEST_CASE("a good cube passes unchanged with its measures", "[mesh_check]") {
  TriMesh m = cube("cube.stl");
  const TriMesh before = m;
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.repairs.empty());
  CHECK(rep.closed);
  CHECK(rep.border_edges == 0);
  CHECK(rep.components == 1);
  CHECK(rep.vertices == 8);
  CHECK(rep.triangles == 12);
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));
  CHECK(rep.area_m2 == Approx(6).margin(kTight));
  CHECK(rep.bbox_min_m == Vec3{0, 0, 0});
  CHECK(rep.bbox_max_m == Vec3{1, 1, 1});
  CHECK(rep.weld_tolerance_m == Approx(1e-9 * std::sqrt(3.0)).epsilon(1e-12));
  CHECK(m.vertices == before.vertices);
  CHECK(m.triangles == before.triangles);
  const std::string text = rep.to_text();
  CHECK_THAT(text, Catch::Contains("cube.stl: closed") && Catch::Contains("12 triangles") &&
                       Catch::Contains("volume: 1 m^3") && Catch::Contains("repairs: none needed"));
}

TEST_CASE("an open mesh is refused with the count and place of its border edges", "[mesh_check]") {
  TriMesh m = cube("die.stl");
  m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4);  // the top face z = 1
  const std::string msg = mesh_error([&] { check_and_repair(m); });
  CHECK_THAT(msg, Catch::StartsWith("die.stl: 4 border edges, the mesh is not closed; first near"));
  const Vec3 at = location_in(msg);
  // the hole's rim lies in z = 1 (4 significant digits in the message: exact for 0, 0.5, 1)
  CHECK(at.z == 1.0);
  CHECK(at.x >= 0.0);
  CHECK(at.x <= 1.0);

  SECTION("allowed as a shell") {
    MeshCheckOptions shell;
    shell.shell = true;
    const MeshReport rep = check_and_repair(m, shell);
    CHECK_FALSE(rep.closed);
    CHECK(rep.border_edges == 4);
    CHECK(rep.repairs.empty());
    CHECK(rep.volume_m3 == 0);
    CHECK(rep.area_m2 == Approx(5).margin(kTight));
    CHECK_THAT(rep.to_text(), Catch::Contains("die.stl: open surface (shell)") && Catch::Contains("border edges: 4"));
  }
}

TEST_CASE("an inside-out mesh is reoriented and reported; refused in check-only mode", "[mesh_check]") {
  TriMesh m = cube("inside_out.stl");
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  REQUIRE(signed_volume(m) == Approx(-1).margin(kTight));
  {
    TriMesh copy = m;
    MeshCheckOptions check_only;
    check_only.repair = false;
    CHECK_THAT(mesh_error([&] { check_and_repair(copy, check_only); }),
               Catch::Contains("inside_out.stl: is inside-out (all 12 triangles face inward)"));
    CHECK(copy.triangles == m.triangles);  // untouched
  }
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.was_inside_out);
  CHECK(rep.inside_out_triangles == 12);
  CHECK(contains(rep.repairs, "was inside-out"));
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));
  CHECK(signed_volume(m) == Approx(1).margin(kTight));  // the mesh itself now faces outward
}

TEST_CASE("inconsistent orientation is made consistent", "[mesh_check]") {
  TriMesh m = cube("one_flipped.stl");
  std::swap(m.triangles[5][1], m.triangles[5][2]);
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.reoriented_triangles == 1);
  CHECK(contains(rep.repairs, "reversed 1 triangles to make the orientation consistent"));
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));
  CHECK(signed_volume(m) == Approx(1).margin(kTight));
}

TEST_CASE("self-intersecting meshes are refused with the place of the first crossing", "[mesh_check]") {
  TriMesh m = cube("two_cubes.stl");
  merge(m, cube("", {0.5, 0.5, 0.5}));
  const std::string msg = mesh_error([&] { check_and_repair(m); });
  CHECK_THAT(msg, Catch::StartsWith("two_cubes.stl: ") && Catch::Contains("pairs of self-intersecting triangles; first near"));
  // the two surfaces cross only on the boundary of the overlap [0.5, 1]^3 (message rounding: 4 digits)
  const Vec3 at = location_in(msg);
  for (int k = 0; k < 3; ++k) {
    CHECK(at[k] >= 0.5 - 1e-3);
    CHECK(at[k] <= 1.0 + 1e-3);
  }
  // the same for a shell: crossing sheets are never accepted
  MeshCheckOptions shell;
  shell.shell = true;
  CHECK_THAT(mesh_error([&] { check_and_repair(m, shell); }), Catch::Contains("self-intersecting"));
}

TEST_CASE("empty meshes, bad indices and non-finite coordinates are refused", "[mesh_check]") {
  TriMesh empty;
  empty.source = "nothing.stl";
  CHECK_THAT(mesh_error([&] { check_and_repair(empty); }), Catch::Contains("nothing.stl: empty mesh"));

  TriMesh bad_index = cube("bad_index.obj");
  bad_index.triangles[4][1] = 8;
  CHECK_THAT(mesh_error([&] { check_and_repair(bad_index); }),
             Catch::Contains("bad_index.obj: triangle 4 refers to vertex 8 but the mesh has 8 vertices"));

  TriMesh nan = cube("nan.stl");
  nan.vertices[6].x = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(mesh_error([&] { check_and_repair(nan); }),
             Catch::Contains("nan.stl: non-finite coordinates: vertex 6 is (nan, 1, 1)"));

  TriMesh unnamed = cube("");
  unnamed.vertices[0].z = std::numeric_limits<double>::infinity();
  CHECK_THAT(mesh_error([&] { check_and_repair(unnamed); }), Catch::StartsWith("mesh: non-finite"));
}

TEST_CASE("duplicate vertices are welded within the relative tolerance and counted", "[mesh_check]") {
  // A triangle soup, as STL stores it: 36 corners for 8 distinct points
  const TriMesh ref = cube("soup.stl");
  TriMesh soup;
  soup.source = "soup.stl";
  for (const auto& t : ref.triangles) {
    const int base = int(soup.vertices.size());
    for (int i : t) soup.vertices.push_back(ref.vertices[i]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }

  SECTION("exact duplicates") {
    TriMesh m = soup;
    const MeshReport rep = check_and_repair(m);
    CHECK(rep.duplicate_vertices == 28);
    CHECK(contains(rep.repairs, "welded 28 duplicate vertices"));
    CHECK(m.vertices.size() == 8);
    CHECK(rep.closed);
    CHECK(rep.volume_m3 == Approx(1).margin(kTight));
  }
  SECTION("duplicates 1e-12 apart are within the default tolerance 1e-9 * sqrt(3)") {
    TriMesh m = soup;
    for (std::size_t i = 0; i < m.vertices.size(); i += 2) m.vertices[i].x += 1e-12;
    const MeshReport rep = check_and_repair(m);
    CHECK(rep.duplicate_vertices == 28);
    CHECK(rep.closed);
  }
  SECTION("1e-6 apart they stay apart (the cube is then open), unless the tolerance is raised") {
    TriMesh m = soup;
    m.vertices[0].x += 1e-6;  // corner 0 of triangle 0: (0,0,0) moved
    CHECK_THAT(mesh_error([&] { TriMesh c = m; check_and_repair(c); }), Catch::Contains("border edges, the mesh is not closed"));
    MeshCheckOptions loose;
    loose.weld_tolerance_rel = 1e-5;  // 1.7e-5 m > 1e-6 m
    const MeshReport rep = check_and_repair(m, loose);
    CHECK(rep.duplicate_vertices == 28);
    CHECK(rep.closed);
    // the cube moved by at most 1e-6 at one corner: volume within 1e-6 (one corner's tetrahedra)
    CHECK(rep.volume_m3 == Approx(1).margin(1e-6));
  }
  SECTION("check-only mode refuses and leaves the mesh alone") {
    TriMesh m = soup;
    MeshCheckOptions check_only;
    check_only.repair = false;
    CHECK_THAT(mesh_error([&] { check_and_repair(m, check_only); }),
               Catch::Contains("soup.stl: 28 duplicate vertices") && Catch::Contains("repair is off"));
    CHECK(m.vertices.size() == 36);
  }
}

TEST_CASE("degenerate triangles are removed and counted", "[mesh_check]") {
  TriMesh m = cube("degenerate.stl");
  // a collapsed triangle (two equal corners)
  m.triangles.push_back({3, 3, 5});
  // a dangling zero-area sliver along the edge (0,0,0)-(1,0,0), through its midpoint
  m.vertices.push_back({0.5, 0, 0});
  m.triangles.push_back({0, 8, 1});
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.degenerate_triangles == 2);
  CHECK(rep.unreferenced_vertices == 1);  // the midpoint is used by nothing else
  CHECK(contains(rep.repairs, "removed 1 degenerate triangles (two corners coincide)"));
  CHECK(contains(rep.repairs, "removed 1 zero-area triangles (collinear corners)"));
  CHECK(m.triangles.size() == 12);
  CHECK(m.vertices.size() == 8);
  CHECK(rep.closed);
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));
}

TEST_CASE("a zero-area cap inside a closed surface is removed by edge collapse", "[mesh_check]") {
  // The bottom face z = 0 is split at M, the midpoint of edge (0,0,0)-(1,0,0), and the front face
  // y = 0 closes against it with a zero-area cap (A, B, M): closed, but with a collinear triangle.
  TriMesh m = cube("cap.stl");
  const int M = 8;
  m.vertices.push_back({0.5, 0, 0});
  // bottom z = 0, normal -z: was (0,2,3), (0,3,1); now fans from M
  m.triangles[0] = {0, 2, M};
  m.triangles[1] = {M, 2, 3};
  m.triangles.push_back({M, 3, 1});
  // front y = 0, normal -y: (0,1,5), (0,5,4) stay; the cap (1, 0, M) closes edge 0->1 of the front
  // against 1->M->0 of the bottom
  m.triangles.push_back({1, 0, M});
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.degenerate_triangles == 1);
  CHECK(contains(rep.repairs, "1 zero-area triangles (collinear corners) by edge flips/collapses"));
  CHECK(rep.closed);
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));
  CHECK(signed_volume(m) == Approx(1).margin(kTight));
}

TEST_CASE("duplicate triangles are reduced to one; opposite coincident triangles are refused", "[mesh_check]") {
  TriMesh m = cube("dup.stl");
  m.triangles.push_back(m.triangles[7]);
  const MeshReport rep = check_and_repair(m);
  CHECK(rep.duplicate_triangles == 1);
  CHECK(m.triangles.size() == 12);
  CHECK(rep.volume_m3 == Approx(1).margin(kTight));

  TriMesh opp = cube("fin.stl");
  opp.triangles.push_back({opp.triangles[7][0], opp.triangles[7][2], opp.triangles[7][1]});
  CHECK_THAT(mesh_error([&] { check_and_repair(opp); }),
             Catch::Contains("fin.stl: 1 pairs of coincident triangles with opposite orientation"));
}

TEST_CASE("non-manifold edges and vertices are refused with their place", "[mesh_check]") {
  // two cubes sharing the edge x = 1, y = 1 (4 triangles on one edge)
  TriMesh edge = cube("shared_edge.stl");
  merge(edge, cube("", {1, 1, 0}));
  const std::string msg = mesh_error([&] { check_and_repair(edge); });
  CHECK_THAT(msg, Catch::StartsWith("shared_edge.stl: 1 non-manifold edges (shared by more than two triangles); first near"));
  const Vec3 at = location_in(msg);
  CHECK(at.x == 1.0);
  CHECK(at.y == 1.0);

  // two cubes touching at the corner (1,1,1), welded there: split apart they would touch (a
  // self-intersection for CGAL), so the vertex is refused by name
  TriMesh corner = cube("shared_corner.stl");
  merge(corner, cube("", {1, 1, 1}));
  const std::string msg2 = mesh_error([&] { check_and_repair(corner); });
  CHECK_THAT(msg2, Catch::StartsWith("shared_corner.stl: 1 non-manifold vertices (surfaces meeting at a single point)"));
  CHECK(location_in(msg2) == Vec3{1, 1, 1});

  // the same two cubes 1 mm apart are a valid closed mesh of two components
  TriMesh apart = cube("apart.stl");
  merge(apart, cube("", {1.001, 1.001, 1.001}));
  const MeshReport rep = check_and_repair(apart);
  CHECK(rep.repairs.empty());
  CHECK(rep.components == 2);
  CHECK(contains(rep.warnings, "2 connected components"));
  CHECK(rep.volume_m3 == Approx(2).margin(kTight));
}

TEST_CASE("a non-orientable surface (Moebius band) is refused", "[mesh_check]") {
  // 24 quads around a circle of radius 1, the width direction turning by pi once around
  TriMesh band;
  band.source = "moebius.stl";
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * i / n;
    const Vec3 radial{std::cos(phi), std::sin(phi), 0};
    const Vec3 across = std::cos(phi / 2) * radial + std::sin(phi / 2) * Vec3{0, 0, 1};
    band.vertices.push_back(radial + 0.2 * across);  // 2i
    band.vertices.push_back(radial - 0.2 * across);  // 2i + 1
  }
  for (int i = 0; i < n; ++i) {
    int a = 2 * i, b = 2 * i + 1, c, d;
    if (i + 1 < n) {
      c = 2 * (i + 1) + 1, d = 2 * (i + 1);
    } else {
      c = 0, d = 1;  // after a half turn the + side meets the - side
    }
    band.triangles.push_back({a, b, c});
    band.triangles.push_back({a, c, d});
  }
  MeshCheckOptions shell;
  shell.shell = true;
  const std::string msg = mesh_error([&] { check_and_repair(band, shell); });
  CHECK_THAT(msg, Catch::Contains("moebius.stl: the surface cannot be oriented consistently"));
  location_in(msg);
}

TEST_CASE("an untwisted band is a valid shell with two border loops", "[mesh_check]") {
  // The counterpart of the Moebius test, so that its refusal is not just any band being refused.
  TriMesh band;
  band.source = "band.stl";
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * i / n;
    band.vertices.push_back({std::cos(phi), std::sin(phi), 0.2});
    band.vertices.push_back({std::cos(phi), std::sin(phi), -0.2});
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    band.triangles.push_back({2 * i, 2 * i + 1, 2 * j + 1});
    band.triangles.push_back({2 * i, 2 * j + 1, 2 * j});
  }
  MeshCheckOptions shell;
  shell.shell = true;
  shell.repair = false;
  const MeshReport rep = check_and_repair(band, shell);
  CHECK(rep.border_edges == 2 * n);
  CHECK(rep.components == 1);
}
