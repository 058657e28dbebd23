// VTK output read back by VTK itself: tests/app/read_vtk.py (python3-vtk9, vtkXMLPolyDataReader)
// reads our .vtp and .pvd files and prints them as JSON; every value must round-trip exactly.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "test_files.h"
#include "atomic_file.h"
#include "vtk_writer.h"

using namespace tiledem;
using tiledem::test::scratch;
using tiledem::test::slurp;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Run read_vtk.py on `file`; the parsed JSON, or null with the reason in `err`.
json read_back(const fs::path& file, std::string& err) {
  const std::string cmd = "/usr/bin/python3 '" + std::string(TILEDEM_SOURCE_DIR) + "/tests/app/read_vtk.py' '" +
                          file.string() + "' 2>&1";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) {
    err = "cannot run " + cmd;
    return nullptr;
  }
  std::string out;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  int rc = ::pclose(pipe);
  if (rc != 0) {
    err = "read_vtk.py failed (" + std::to_string(rc) + "): " + out;
    return nullptr;
  }
  return json::parse(out);
}

// A few granules with distinct values in every array.
Particles some_granules(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    p.x.push_back({u(rng), u(rng), u(rng) * 1e-3});
    p.v.push_back({u(rng), u(rng), u(rng)});
    p.w.push_back({u(rng) * 100, u(rng) * 100, u(rng) * 100});
    p.f.push_back({});
    p.t.push_back({});
    p.radius.push_back(1e-4 * (1.5 + u(rng)));
    p.inv_mass.push_back(1.0);
    p.inv_inertia.push_back(1.0);
    p.material.push_back(static_cast<std::int32_t>(i % 2));
    p.size_class.push_back(static_cast<std::int32_t>(i % 3));
    p.id.push_back(static_cast<std::int64_t>(1000000000000LL + 7 * i));
    p.coordination.push_back(static_cast<std::int32_t>(i % 7));
  }
  return p;
}

}  // namespace

TEST_CASE("granule .vtp round-trips through VTK's reader", "[vtk]") {
  const fs::path dir = scratch("vtk_granules");
  const Particles p = some_granules(37, 11);
  const fs::path file = dir / "granules_000001.vtp";
  write_granules_vtp(file.string(), p, 0.125, {"granule", "coarse granule & dust"});
  CHECK_FALSE(fs::exists(file.string() + ".tmp." + std::to_string(::getpid())));

  std::string err;
  json j = read_back(file, err);
  INFO(err);
  REQUIRE_FALSE(j.is_null());
  CHECK(j["points"] == 37);
  CHECK(j["verts"] == 37);
  CHECK(j["polys"] == 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      CHECK(j["coordinates"][3 * i + k].get<double>() == p.x[i][k]);
      CHECK(j["point_data"]["velocity"]["values"][3 * i + k].get<double>() == p.v[i][k]);
      CHECK(j["point_data"]["angular_velocity"]["values"][3 * i + k].get<double>() == p.w[i][k]);
    }
    CHECK(j["point_data"]["radius"]["values"][i].get<double>() == p.radius[i]);
    CHECK(j["point_data"]["diameter"]["values"][i].get<double>() == 2 * p.radius[i]);
    CHECK(j["point_data"]["id"]["values"][i].get<double>() == static_cast<double>(p.id[i]));
    CHECK(j["point_data"]["material"]["values"][i].get<int>() == p.material[i]);
    CHECK(j["point_data"]["size_class"]["values"][i].get<int>() == p.size_class[i]);
    CHECK(j["point_data"]["coordination"]["values"][i].get<int>() == p.coordination[i]);
  }
  CHECK(j["point_data"]["velocity"]["components"] == 3);
  CHECK(j["point_data"]["radius"]["type"] == "double");
  CHECK(j["point_data"]["id"]["type"] == "long long");
  CHECK(j["point_data"]["material"]["type"] == "int");
  CHECK(j["field_data"]["TimeValue"]["values"][0].get<double>() == 0.125);
  CHECK(j["field_data"]["material_names"]["values"] == json({"granule", "coarse granule & dust"}));
}

TEST_CASE("granule .vtp: no granules, and missing diagnostics written as zeros", "[vtk]") {
  const fs::path dir = scratch("vtk_empty");
  std::string err;
  write_granules_vtp((dir / "empty.vtp").string(), Particles{}, 0.0);
  json j = read_back(dir / "empty.vtp", err);
  INFO(err);
  REQUIRE_FALSE(j.is_null());
  CHECK(j["points"] == 0);

  Particles p = some_granules(5, 3);
  p.coordination.clear();
  p.size_class.clear();
  write_granules_vtp((dir / "no_diag.vtp").string(), p, 1.0);
  j = read_back(dir / "no_diag.vtp", err);
  REQUIRE_FALSE(j.is_null());
  CHECK(j["point_data"]["coordination"]["values"] == json({0, 0, 0, 0, 0}));
  CHECK(j["point_data"]["size_class"]["values"] == json({0, 0, 0, 0, 0}));

  p.radius.pop_back();
  CHECK_THROWS_WITH(write_granules_vtp((dir / "bad.vtp").string(), p, 1.0),
                    Catch::Contains("granule array `radius` has 4 entries for 5 granules"));
  CHECK_FALSE(fs::exists(dir / "bad.vtp"));
}

TEST_CASE("wall surfaces .vtp: triangles, wall index, names, pose", "[vtk]") {
  const fs::path dir = scratch("vtk_walls");
  SurfaceMesh box = box_surface("die", {0, 0, 0}, {0.01, 0.02, 0.03}, true);
  REQUIRE(box.triangles.size() == 10);
  // Box normals point into the box: the floor's normal is +z
  {
    const auto& t = box.triangles[0];
    Vec3 nrm = cross(box.vertices[t[1]] - box.vertices[t[0]], box.vertices[t[2]] - box.vertices[t[0]]);
    CHECK(nrm.z > 0);
    // every face normal points to the box centre
    const Vec3 c{0.005, 0.01, 0.015};
    for (const auto& tri : box.triangles) {
      Vec3 a = box.vertices[tri[0]], b = box.vertices[tri[1]], d = box.vertices[tri[2]];
      CHECK(dot(cross(b - a, d - a), c - a) > 0);
    }
  }
  RigidState pose;
  pose.position = {0, 0, 0.5};
  pose.orientation = Quat::axis_angle({0, 0, 1}, M_PI / 2);
  SurfaceMesh punch = to_world(plane_patch("punch", {0, 0, 0}, {0, 0, -1}, 0.02), pose);
  REQUIRE(punch.triangles.size() == 2);
  {
    const auto& t = punch.triangles[0];
    Vec3 nrm = cross(punch.vertices[t[1]] - punch.vertices[t[0]], punch.vertices[t[2]] - punch.vertices[t[0]]);
    CHECK(nrm.z < 0);  // the patch faces its normal
    for (const Vec3& v : punch.vertices) CHECK(v.z == Approx(0.5));
  }

  const fs::path file = dir / "walls_000003.vtp";
  write_surfaces_vtp(file.string(), {box, punch}, 0.25);
  std::string err;
  json j = read_back(file, err);
  INFO(err);
  REQUIRE_FALSE(j.is_null());
  CHECK(j["points"] == 12);
  CHECK(j["polys"] == 12);
  CHECK(j["polygons"][0] == json({0, 1, 3}));
  CHECK(j["polygons"][10] == json({8, 9, 10}));  // the punch's vertices follow the box's 8
  std::vector<int> wall = j["cell_data"]["wall"]["values"].get<std::vector<int>>();
  CHECK(std::count(wall.begin(), wall.end(), 0) == 10);
  CHECK(std::count(wall.begin(), wall.end(), 1) == 2);
  CHECK(j["field_data"]["wall_names"]["values"] == json({"die", "punch"}));
  CHECK(j["field_data"]["TimeValue"]["values"][0].get<double>() == 0.25);
  for (std::size_t i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) CHECK(j["coordinates"][3 * (8 + i) + k].get<double>() == punch.vertices[i][k]);

  SurfaceMesh bad = punch;
  bad.triangles.push_back({0, 1, 4});
  CHECK_THROWS_WITH(write_surfaces_vtp((dir / "bad.vtp").string(), {bad}, 0),
                    Catch::Contains("surface `punch` has a triangle with vertex 4 of 4"));
}

TEST_CASE("pvd collection: a time series VTK reads, rewritten after each frame, kept on restart", "[vtk]") {
  const fs::path dir = scratch("vtk_pvd");
  const fs::path pvd = dir / "granules.pvd";
  fs::create_directories(dir / "frames");
  {
    PvdCollection c(pvd.string());
    for (int k = 0; k < 3; ++k) {
      std::string name = "frames/granules_" + std::to_string(k) + ".vtp";
      write_granules_vtp((dir / name).string(), some_granules(4 + k, k), 0.1 * k);
      // relative to the .pvd folder, or absolute: both land as relative paths
      c.add(0.1 * k, k == 1 ? (dir / name).string() : name);
      std::string err;
      json j = read_back(pvd, err);
      INFO(err);
      REQUIRE_FALSE(j.is_null());
      REQUIRE(j["datasets"].size() == static_cast<std::size_t>(k + 1));
    }
  }
  std::string err;
  json j = read_back(pvd, err);
  INFO(err);
  REQUIRE_FALSE(j.is_null());
  CHECK(j["datasets"][1]["file"] == "frames/granules_1.vtp");
  CHECK(j["datasets"][2]["points"] == 6);
  CHECK(j["datasets"][2]["timestep"].get<double>() == 0.2);

  // A restart from t = 0.1 keeps the first two frames and appends after them
  PvdCollection r(pvd.string(), true);
  REQUIRE(r.entries().size() == 3);
  CHECK(r.entries()[2].time_s == 0.2);
  r.drop_after(0.1);
  CHECK(r.entries().size() == 2);
  write_granules_vtp((dir / "frames/granules_r.vtp").string(), some_granules(9, 9), 0.15);
  r.add(0.15, "frames/granules_r.vtp");
  j = read_back(pvd, err);
  REQUIRE_FALSE(j.is_null());
  REQUIRE(j["datasets"].size() == 3);
  CHECK(j["datasets"][2]["points"] == 9);

  // Without keep_existing, the old collection is replaced
  PvdCollection fresh(pvd.string());
  fresh.add(0, "frames/granules_0.vtp");
  j = read_back(pvd, err);
  CHECK(j["datasets"].size() == 1);

  // Names that need escaping survive
  PvdCollection odd((dir / "odd.pvd").string());
  write_granules_vtp((dir / "a&b <c>.vtp").string(), some_granules(2, 1), 0);
  odd.add(0, "a&b <c>.vtp");
  CHECK(PvdCollection((dir / "odd.pvd").string(), true).entries().at(0).file == "a&b <c>.vtp");
  j = read_back(dir / "odd.pvd", err);
  INFO(err);
  CHECK(j["datasets"][0]["points"] == 2);
}

TEST_CASE("the reader script refuses a broken file", "[vtk]") {
  const fs::path dir = scratch("vtk_broken");
  write_granules_vtp((dir / "g.vtp").string(), some_granules(50, 2), 0);
  std::string bytes;
  {
    std::ifstream in(dir / "g.vtp", std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  write_file_atomic((dir / "cut.vtp").string(), bytes.substr(0, bytes.size() / 2));
  std::string err;
  CHECK(read_back(dir / "cut.vtp", err).is_null());
  CHECK_THAT(err, Catch::Contains("could not read"));
}
