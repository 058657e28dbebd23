// load_mesh / save_stl: a unit cube in every format, placement, and every file defect's message.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <assimp/Importer.hpp>

#include "mesh_check.h"
#include "mesh_io.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

// Unit cube [0,1]^3: corner k = (k&1, k>>1&1, k>>2&1), triangles counter-clockwise from outside.
const std::vector<Vec3> kCubeCorners = [] {
  std::vector<Vec3> v;
  for (int k = 0; k < 8; ++k) v.push_back({double(k & 1), double(k >> 1 & 1), double(k >> 2 & 1)});
  return v;
}();
const std::vector<std::array<int, 3>> kCubeTris = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                                   {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};

// A fresh folder per test process, removed at exit.
struct TempDir {
  fs::path dir;
  TempDir() {
    dir = fs::temp_directory_path() / ("tiledem_test_mesh_io_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};
const TempDir& tmp() {
  static TempDir t;
  return t;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string ascii_stl(const std::vector<Vec3>& v, const std::vector<std::array<int, 3>>& tris) {
  std::ostringstream s;
  s.precision(17);
  s << "solid cube\n";
  for (const auto& t : tris) {
    s << " facet normal 0 0 0\n  outer loop\n";
    for (int i : t) s << "   vertex " << v[i].x << " " << v[i].y << " " << v[i].z << "\n";
    s << "  endloop\n endfacet\n";
  }
  s << "endsolid cube\n";
  return s.str();
}

void put_u32(std::string& b, std::uint32_t u) {
  for (int k = 0; k < 4; ++k) b.push_back(char((u >> (8 * k)) & 0xff));
}
void put_f32(std::string& b, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(b, u);
}
std::string binary_stl(const std::vector<Vec3>& v, const std::vector<std::array<int, 3>>& tris) {
  std::string b(80, ' ');
  b.replace(0, 11, "binary cube");
  put_u32(b, std::uint32_t(tris.size()));
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) put_f32(b, 0.0f);
    for (int i : t) put_f32(b, float(v[i].x)), put_f32(b, float(v[i].y)), put_f32(b, float(v[i].z));
    b.push_back(0), b.push_back(0);
  }
  return b;
}

std::string obj_text(const std::vector<Vec3>& v, const std::vector<std::array<int, 3>>& tris, bool two_objects) {
  std::ostringstream s;
  s.precision(17);
  for (const Vec3& p : v) s << "v " << p.x << " " << p.y << " " << p.z << "\n";
  for (std::size_t t = 0; t < tris.size(); ++t) {
    if (two_objects && (t == 0 || t == tris.size() / 2)) s << "o part" << (t == 0 ? 1 : 2) << "\n";
    s << "f " << tris[t][0] + 1 << " " << tris[t][1] + 1 << " " << tris[t][2] + 1 << "\n";
  }
  return s.str();
}

std::string ply_text(const std::vector<Vec3>& v, const std::vector<std::array<int, 3>>& tris) {
  std::ostringstream s;
  s.precision(17);
  s << "ply\nformat ascii 1.0\nelement vertex " << v.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << tris.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& p : v) s << p.x << " " << p.y << " " << p.z << "\n";
  for (const auto& t : tris) s << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return s.str();
}

// The message of the MeshError that f throws ("" if it throws none).
template <class F>
std::string mesh_error(F f) {
  try {
    f();
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

// Does `mesh` have a vertex within tol of p?
bool has_vertex(const TriMesh& mesh, const Vec3& p, double tol) {
  for (const Vec3& v : mesh.vertices)
    if (norm(v - p) <= tol) return true;
  return false;
}

}  // namespace

TEST_CASE("a unit cube loads from ASCII STL, binary STL, OBJ and PLY as 8 welded vertices and 12 triangles",
          "[mesh_io]") {
  struct Case {
    std::string name, content;
  };
  const std::vector<Case> cases = {
      {"cube_ascii.stl", ascii_stl(kCubeCorners, kCubeTris)},
      {"cube_binary.stl", binary_stl(kCubeCorners, kCubeTris)},
      {"cube.obj", obj_text(kCubeCorners, kCubeTris, false)},
      {"cube_two_objects.obj", obj_text(kCubeCorners, kCubeTris, true)},  // two meshes, welded across
      {"cube.ply", ply_text(kCubeCorners, kCubeTris)},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const std::string path = tmp().file(c.name);
    write_text(path, c.content);
    TriMesh m = load_mesh(path);
    CHECK(m.source == path);
    CHECK(m.vertices.size() == 8);
    CHECK(m.triangles.size() == 12);
    for (const Vec3& corner : kCubeCorners) CHECK(has_vertex(m, corner, 0.0));  // 0 and 1 are exact in float
    // Closed, outward, nothing to repair; volume 1 and area 6 exactly (sums of products of 0 and 1;
    // the 1e-12 margin only covers the order of summation)
    MeshCheckOptions check_only;
    check_only.repair = false;
    const MeshReport rep = check_and_repair(m, check_only);
    CHECK(rep.closed);
    CHECK(rep.repairs.empty());
    CHECK(rep.volume_m3 == Approx(1.0).margin(1e-12));
    CHECK(rep.area_m2 == Approx(6.0).margin(1e-12));
  }
}

TEST_CASE("STL flavour detection: a binary header may say solid, an ASCII name may be UTF-8", "[mesh_io]") {
  // binary STL whose 80-byte header starts with "solid" (some exporters do this)
  std::string b = binary_stl(kCubeCorners, kCubeTris);
  b.replace(0, 11, "solid cube ");
  const std::string bin = tmp().file("solid_header_binary.stl");
  write_text(bin, b);
  CHECK(load_mesh(bin).triangles.size() == 12);
  // ASCII STL with a non-ASCII (UTF-8) solid name
  std::string a = ascii_stl(kCubeCorners, kCubeTris);
  a.replace(0, 10, "solid W\xc3\xbcrfel");
  const std::string asc = tmp().file("utf8_name_ascii.stl");
  write_text(asc, a);
  CHECK(load_mesh(asc).triangles.size() == 12);
  // the same binary file truncated is still recognised as a truncated binary STL
  b.resize(b.size() - 50);
  const std::string cut = tmp().file("solid_header_truncated.stl");
  write_text(cut, b);
  CHECK_THAT(mesh_error([&] { load_mesh(cut); }), Catch::Contains("truncated binary STL"));
}

TEST_CASE("load_mesh applies world = rotation * (scale * p) + translation", "[mesh_io]") {
  const std::string path = tmp().file("placed_cube.stl");
  write_text(path, binary_stl(kCubeCorners, kCubeTris));
  MeshPlacement place;
  place.scale = 0.001;  // a file in millimetres
  place.translation_m = {1.0, -2.0, 0.5};
  place.rotation = Quat::axis_angle({0, 0, 1}, M_PI / 2);  // +x -> +y, +y -> -x
  const TriMesh m = load_mesh(path, place);
  REQUIRE(m.vertices.size() == 8);
  // corner (1,0,0) mm -> rotated (0, 0.001, 0) m -> (1, -1.999, 0.5); corner (0,1,1) -> (-0.001, 0, 0.001)
  // -> (0.999, -2, 0.501). Tolerance 1e-12 m: cos(pi/2) is 6e-17, not 0, and the sums round at 1e-16.
  CHECK(has_vertex(m, {1.0, -1.999, 0.5}, 1e-12));
  CHECK(has_vertex(m, {0.999, -2.0, 0.501}, 1e-12));
  CHECK(has_vertex(m, {0.999, -1.999, 0.501}, 1e-12));  // corner (1,1,1)
  for (const Vec3& corner : kCubeCorners) {
    const Vec3 w = place.rotation.rotate(0.001 * corner) + place.translation_m;
    CHECK(has_vertex(m, w, 1e-12));
  }
  // A rigid placement keeps the cube closed and outward; the volume scales with scale^3 (1e-9 m^3).
  // Coordinates near 2 m carry ~4e-16 m of rounding, 4e-13 of the 1 mm edge, so the volume is good to
  // ~1e-12 relative; 1e-9 leaves margin
  TriMesh copy = m;
  const MeshReport rep = check_and_repair(copy);
  CHECK(rep.repairs.empty());
  CHECK(rep.volume_m3 == Approx(1e-9).epsilon(1e-9));
}

TEST_CASE("load_mesh refuses an invalid placement", "[mesh_io]") {
  const std::string path = tmp().file("cube_for_placement.stl");
  write_text(path, binary_stl(kCubeCorners, kCubeTris));
  MeshPlacement bad;
  bad.scale = 0;
  const std::string msg = mesh_error([&] { load_mesh(path, bad); });
  CHECK_THAT(msg, Catch::Contains("cube_for_placement.stl") && Catch::Contains("scale"));
  bad.scale = 1;
  bad.rotation = Quat(0, 0, 0, 0);
  CHECK_THAT(mesh_error([&] { load_mesh(path, bad); }), Catch::Contains("rotation"));
}

TEST_CASE("load_mesh keeps vertices that are close but not equal (no hidden weld tolerance)", "[mesh_io]") {
  // Two triangles whose corners (0,1,0) and (0,1+1e-6,0) differ by 1e-6 file units: assimp's
  // JoinIdenticalVertices would merge such corners at its own absolute epsilon; load_mesh must not
  std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 1 + 3e-6, 0}};
  const std::string path = tmp().file("close_corners.stl");
  write_text(path, ascii_stl(v, {{0, 1, 2}, {1, 3, 4}}));
  CHECK(load_mesh(path).vertices.size() == 5);
}

TEST_CASE("load_mesh names the file and the defect for every bad file", "[mesh_io]") {
  SECTION("missing file") {
    const std::string path = tmp().file("no_such_die.stl");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }), Catch::Contains("no_such_die.stl") && Catch::Contains("no such file"));
  }
  SECTION("a folder") {
    CHECK_THAT(mesh_error([&] { load_mesh(tmp().dir.string()); }), Catch::Contains("not a regular file"));
  }
  SECTION("empty file") {
    const std::string path = tmp().file("empty.stl");
    write_text(path, "");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }), Catch::Contains("empty.stl") && Catch::Contains("empty file"));
  }
  SECTION("ASCII STL without facets") {
    const std::string path = tmp().file("no_facets.stl");
    write_text(path, "solid nothing\nendsolid nothing\n");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }),
               Catch::Contains("no_facets.stl") && (Catch::Contains("no triangles") || Catch::Contains("unreadable")));
  }
  SECTION("binary STL announcing 0 triangles") {
    const std::string path = tmp().file("zero.stl");
    write_text(path, binary_stl({}, {}));
    CHECK_THAT(mesh_error([&] { load_mesh(path); }), Catch::Contains("zero.stl") && Catch::Contains("empty mesh"));
  }
  SECTION("truncated binary STL") {
    std::string b = binary_stl(kCubeCorners, kCubeTris);
    b.resize(b.size() - 20);  // the last triangle is cut
    const std::string path = tmp().file("truncated.stl");
    write_text(path, b);
    const std::string msg = mesh_error([&] { load_mesh(path); });
    CHECK_THAT(msg, Catch::Contains("truncated.stl") && Catch::Contains("truncated binary STL") &&
                        Catch::Contains("announces 12 triangles") && Catch::Contains("11 complete triangles"));
  }
  SECTION("binary STL shorter than its header") {
    const std::string path = tmp().file("stub.stl");
    write_text(path, std::string(40, '\1'));
    CHECK_THAT(mesh_error([&] { load_mesh(path); }), Catch::Contains("stub.stl") && Catch::Contains("84-byte header"));
  }
  SECTION("binary STL with a NaN coordinate") {
    std::vector<Vec3> v = kCubeCorners;
    v[7].y = std::numeric_limits<double>::quiet_NaN();  // corner 7 is corner 2 of triangle 2
    const std::string path = tmp().file("nan_binary.stl");
    write_text(path, binary_stl(v, kCubeTris));
    const std::string msg = mesh_error([&] { load_mesh(path); });
    CHECK_THAT(msg, Catch::Contains("nan_binary.stl") && Catch::Contains("non-finite") &&
                        Catch::Contains("vertex 2 of triangle 2") && Catch::Contains("nan"));
  }
  SECTION("ASCII STL with an inf coordinate") {
    std::string text = ascii_stl(kCubeCorners, kCubeTris);
    const std::size_t at = text.find("vertex 1 1 1");
    REQUIRE(at != std::string::npos);
    text.replace(at, 12, "vertex 1 inf 1");
    const std::string path = tmp().file("inf_ascii.stl");
    write_text(path, text);
    const std::string msg = mesh_error([&] { load_mesh(path); });
    CHECK_THAT(msg, Catch::Contains("inf_ascii.stl") && Catch::Contains("non-finite") && Catch::Contains("inf"));
  }
  SECTION("OBJ with a NaN coordinate") {
    std::vector<Vec3> v = kCubeCorners;
    v[3].z = std::numeric_limits<double>::quiet_NaN();
    const std::string path = tmp().file("nan.obj");
    write_text(path, obj_text(v, kCubeTris, false));
    const std::string msg = mesh_error([&] { load_mesh(path); });
    CHECK_THAT(msg, Catch::Contains("nan.obj") && Catch::Contains("non-finite"));
  }
  SECTION("unknown format") {
    const std::string path = tmp().file("notes.xyzmesh");
    write_text(path, "this is not a mesh\n");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }),
               Catch::Contains("notes.xyzmesh") && Catch::Contains("unreadable or unknown mesh format"));
  }
  SECTION("OFF whose header promises more faces than it holds") {
    // Found by tests/fuzz/fuzz_mesh.cpp: assimp's OFF importer leaves faces without corners, and its
    // triangulation step then fails an assertion that aborted the program; assimp's own validation
    // step now refuses the scene first. 12 faces: fewer than the file's 61 bytes, so that the count
    // check before assimp (the next test case) lets it through to assimp
    const std::string path = tmp().file("short.off");
    write_text(path, "OFF\n8 12 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }), Catch::Contains("short.off") && Catch::Contains("unreadable"));
  }
  SECTION("garbage PLY") {
    const std::string path = tmp().file("garbage.ply");
    write_text(path, "ply\nformat ascii 1.0\nelement vertex 3\nend_header\nnot numbers at all\n");
    CHECK_THAT(mesh_error([&] { load_mesh(path); }),
               Catch::Contains("garbage.ply") && Catch::Contains("line 5 ('vertex' 0): 4 numbers where the header asks for 0"));
  }
}

TEST_CASE("save_stl writes binary STL atomically that load_mesh reads back", "[mesh_io]") {
  TriMesh cube;
  // a cube not at the origin, with coordinates exact in float (multiples of 1/8)
  for (const Vec3& c : kCubeCorners) cube.vertices.push_back(0.5 * c + Vec3{0.125, -0.25, 2.0});
  cube.triangles = kCubeTris;
  const std::string path = tmp().file("saved.stl");
  save_stl(cube, path);
  CHECK(fs::file_size(path) == 84 + 50 * 12);
  CHECK_FALSE(fs::exists(path + ".tmp"));
  const TriMesh back = load_mesh(path);
  REQUIRE(back.triangles.size() == 12);
  REQUIRE(back.vertices.size() == 8);
  // Same triangles, corner by corner (exact: every coordinate is a float)
  for (std::size_t t = 0; t < 12; ++t)
    for (int k = 0; k < 3; ++k) CHECK(back.vertices[back.triangles[t][k]] == cube.vertices[cube.triangles[t][k]]);
  // Overwrite in place: the old file is replaced
  cube.triangles.pop_back();
  save_stl(cube, path);
  CHECK(fs::file_size(path) == 84 + 50 * 11);
}

TEST_CASE("save_stl refuses a mesh with a bad index and leaves no file behind", "[mesh_io]") {
  TriMesh bad;
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad.triangles = {{0, 1, 3}};
  const std::string path = tmp().file("bad_index.stl");
  CHECK_THAT(mesh_error([&] { save_stl(bad, path); }), Catch::Contains("bad_index.stl") && Catch::Contains("vertex 3"));
  CHECK_FALSE(fs::exists(path));
  CHECK_FALSE(fs::exists(path + ".tmp"));
}

TEST_CASE("a failed assertion inside assimp is an exception, not an abort", "[mesh_io]") {
  // Importer::GetImporter(nullptr) fails the assertion `nullptr != szExtension` in Debian's assimp
  // (built with its assertions on). mesh_io.cpp defines the function assimp calls then, so that it
  // throws instead of calling abort(); if the dynamic linker stopped binding libassimp's call to our
  // definition, this test would abort rather than pass.
  Assimp::Importer imp;
  CHECK_THROWS_WITH(imp.GetImporter(static_cast<const char*>(nullptr)), Catch::Contains("internal check failed"));
}

TEST_CASE("the mesh fuzzer's finds load or are refused, never crash", "[mesh_io][fuzz]") {
  // tests/fuzz/regressions: inputs on which tools/fuzz.sh once found a crash, an abort or a leak (each
  // named for its defect); here under the normal build and the sanitizer build (tools/test-sanitize.sh)
  const fs::path dir = fs::path(TILEDEM_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".stl" && ext != ".obj" && ext != ".ply" && ext != ".off") continue;
    ++files;
    INFO(e.path().string());
    for (bool shell : {false, true}) {
      try {
        TriMesh m = load_mesh(e.path().string());
        MeshCheckOptions opt;
        opt.shell = shell;
        check_and_repair(m, opt);
      } catch (const MeshError& err) {
        CHECK_THAT(err.what(), Catch::Contains(e.path().filename().string()));  // the refusal names the file
      }
    }
  }
  CHECK(files >= 3);
}

TEST_CASE("OFF and PLY headers announcing more elements than the file holds are refused before assimp", "[mesh_io]") {
  // assimp allocates the announced counts first: 8 999 999 910 vertices asked it for 49 GB (found by
  // tools/fuzz.sh; tests/fuzz/regressions/huge_vertex_count.off). Each element takes at least a byte.
  const std::string off = tmp().file("huge.off"), off2 = tmp().file("huge_faces.off"), ply = tmp().file("huge.ply");
  write_text(off, "OFF\n8999999910\n1 0 0\n1 1 0\n0 1 0\n");
  write_text(off2, "OFF # a comment\n# another\n4 99999999 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
  write_text(ply, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                  "element face 123456789012\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THROWS_WITH(load_mesh(off), Catch::Contains("huge.off") && Catch::Contains("announces 8999999910 vertices"));
  CHECK_THROWS_WITH(load_mesh(off2), Catch::Contains("announces 99999999 faces"));
  // The count glued to the keyword, as assimp reads it (13 GB asked for: tests/fuzz/regressions/
  // off_count_in_keyword.off), and one followed by letters
  const std::string off3 = tmp().file("glued.off"), off4 = tmp().file("letters.off");
  write_text(off3, "OFF66666666666666666666\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n");
  write_text(off4, "OFF\n99999999x 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THROWS_WITH(load_mesh(off3), Catch::Contains("announces 66666666666666666666 vertices"));
  CHECK_THROWS_WITH(load_mesh(off4), Catch::Contains("announces 99999999x vertices"));
  CHECK_THROWS_WITH(load_mesh(ply), Catch::Contains("announces 123456789012 'face' elements"));
  // A PLY header that never ends, or with a malformed list property, is refused (assimp's parser looped
  // forever on "property list uchar" without end_header: tests/fuzz/regressions/ply_no_end_header.ply)
  const std::string ply2 = tmp().file("no_end.ply"), ply3 = tmp().file("bad_list.ply");
  write_text(ply2, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");  // ends in the header
  write_text(ply3, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THROWS_WITH(load_mesh(ply2), Catch::Contains("no_end.ply") && Catch::Contains("no end_header"));
  CHECK_THROWS_WITH(load_mesh(ply3), Catch::Contains("line 8 of the PLY header") && Catch::Contains("property list"));
  const std::string ply4 = tmp().file("bad_keyword.ply");  // tests/fuzz/regressions/ply_bad_keyword.ply crashed assimp
  write_text(ply4, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\npropderty float z\n"
                   "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  CHECK_THROWS_WITH(load_mesh(ply4), Catch::Contains("line 6 of the PLY header") && Catch::Contains("unknown keyword `propderty`"));
  // An ASCII body checked against its header: a vertex line cut short, a face index out of range
  // (assimp crashed with SIGBUS on a body line cut in two: found by tools/fuzz.sh)
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string ply5 = tmp().file("cut.ply"), ply6 = tmp().file("index.ply"), ply7 = tmp().file("tri.ply");
  write_text(ply5, head + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n");
  write_text(ply6, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  write_text(ply7, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THROWS_WITH(load_mesh(ply5), Catch::Contains("line 11 ('vertex' 1): expected a number for each property"));
  CHECK_THROWS_WITH(load_mesh(ply6), Catch::Contains("line 13 ('face' 0): vertex index 3 is not one of the 3 vertices"));
  CHECK(load_mesh(ply7).triangles.size() == 1);
  // A binary body walked against its header, in either byte order: cut short, an index out of range, valid
  auto binary_ply = [](bool little, const std::string& index_type, std::int64_t last_index, std::size_t cut) {
    std::string h = std::string("ply\nformat ") + (little ? "binary_little_endian" : "binary_big_endian") +
                    " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar " + index_type + " vertex_indices\nend_header\n";
    std::string b;
    auto put = [&](std::uint64_t v, int n) {
      for (int k = 0; k < n; ++k) b.push_back(static_cast<char>((v >> (8 * (little ? k : n - 1 - k))) & 0xff));
    };
    const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    for (float f : xyz) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put(u, 4);
    }
    const int nb = index_type == "uchar" ? 1 : index_type == "ushort" ? 2 : 4;
    put(3, 1);
    put(0, nb);
    put(1, nb);
    put(static_cast<std::uint64_t>(last_index), nb);
    return h + b.substr(0, b.size() - cut);
  };
  const std::string b1 = tmp().file("bin_le.ply"), b2 = tmp().file("bin_be.ply"), b3 = tmp().file("bin_cut.ply"),
                    b4 = tmp().file("bin_index.ply"), b5 = tmp().file("bin_neg.ply"), b6 = tmp().file("bin_type.ply");
  write_text(b1, binary_ply(true, "int", 2, 0));
  write_text(b2, binary_ply(false, "uint", 2, 0));
  write_text(b3, binary_ply(true, "int", 2, 3));
  write_text(b4, binary_ply(false, "ushort", 3, 0));
  write_text(b5, binary_ply(true, "int", -1, 0));
  write_text(b6, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty flaot x\nend_header\n");
  CHECK(load_mesh(b1).triangles.size() == 1);
  CHECK(load_mesh(b2).triangles.size() == 1);
  CHECK_THROWS_WITH(load_mesh(b3), Catch::Contains("bin_cut.ply") && Catch::Contains("'face' 0") &&
                                       Catch::Contains("the body ends inside a list"));
  CHECK_THROWS_WITH(load_mesh(b4), Catch::Contains("'face' 0") && Catch::Contains("vertex index 3 is not one of the 3 vertices"));
  CHECK_THROWS_WITH(load_mesh(b5), Catch::Contains("vertex index -1 is not one of the 3 vertices"));
  CHECK_THROWS_WITH(load_mesh(b6), Catch::Contains("line 4 of the PLY header") && Catch::Contains("unknown property type `flaot`"));
  // Counts the file can hold pass the check (the tetrahedron loads)
  const std::string ok = tmp().file("tetra.off");
  write_text(ok, "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  CHECK(load_mesh(ok).triangles.size() == 4);
}
