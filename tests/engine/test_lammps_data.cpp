// LAMMPS data files (atom_style sphere): a written file reads back to the same doubles, a file laid out
// as LAMMPS's write_data lays it out is read, and malformed files are refused naming file and line.
// Then the pour benchmark: a tiny pour runs to a sane state, the same at 1 and 2 threads.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "bench.h"
#include "lammps_data.h"

using namespace tiledem;

namespace {

std::string tmp_path(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / "tiledem_test_lammps_data";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

std::string write_text(const std::string& name, const std::string& text) {
  std::string p = tmp_path(name);
  std::ofstream(p) << text;
  return p;
}

// A file in the layout of LAMMPS's write_data (image flags, a Velocities section, comments)
const char* kGood =
    "LAMMPS data file via write_data, version 29 Sep 2021, timestep = 100, units = si\n"  // line 1
    "\n"
    "3 atoms\n"
    "1 atom types\n"
    "\n"
    "0 0.04 xlo xhi\n"
    "0 0.04 ylo yhi\n"
    "0 0.02 zlo zhi\n"
    "\n"
    "Atoms # sphere\n"  // line 10
    "\n"
    "1 1 0.001 2000 0.01 0.01 0.0005 0 0 0\n"  // line 12
    "2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0\n"
    "3 1 0.00095 2000 0.02 0.03 0.004 0 0 0\n"
    "\n"
    "Velocities\n"
    "\n"
    "1 0 0 -1 0 0 0\n"
    "3 0.5 0 -1 0 10 0\n"
    "2 0 0 -1 0 0 0\n";

}  // namespace

TEST_CASE("LAMMPS data file: written and read back to the same doubles", "[lammps_data]") {
  LammpsData d;
  d.lo = {-0.01, 0.1 / 3, 0};
  d.hi = {0.04, 0.2, std::nextafter(0.02, 1.0)};
  d.has_velocities = true;
  for (int k = 0; k < 50; ++k) {
    DataAtom a;
    a.id = 1000 - 7 * k;  // ids need not be in order or dense
    a.diameter = 1e-3 * (1 + std::sqrt(2.0) * 1e-3 * k);
    a.density = 2000;
    a.x = {0.04 * k / 50.0 - 0.0099, 0.1 / 3 + 1e-4 * (1 + std::sin(k)), 0.02 * std::exp(-k)};
    a.v = {std::sqrt(3.0) * k, -1.0 / 7, 1e-300 * k};
    a.w = {-k * M_PI, 0, 1.0 / 3};
    d.atoms.push_back(a);
  }
  const std::string p = tmp_path("roundtrip.data");
  write_lammps_data(p, d, "tiledem test");
  LammpsData r = read_lammps_data(p);
  REQUIRE(r.atoms.size() == d.atoms.size());
  CHECK(r.has_velocities);
  CHECK(r.lo.x == d.lo.x);
  CHECK(r.lo.y == d.lo.y);
  CHECK(r.hi.z == d.hi.z);
  for (std::size_t k = 0; k < d.atoms.size(); ++k) {
    // exact: 17 significant digits identify a double
    CHECK(r.atoms[k].id == d.atoms[k].id);
    CHECK(r.atoms[k].diameter == d.atoms[k].diameter);
    CHECK(r.atoms[k].x.x == d.atoms[k].x.x);
    CHECK(r.atoms[k].x.y == d.atoms[k].x.y);
    CHECK(r.atoms[k].x.z == d.atoms[k].x.z);
    CHECK(r.atoms[k].v.x == d.atoms[k].v.x);
    CHECK(r.atoms[k].v.z == d.atoms[k].v.z);
    CHECK(r.atoms[k].w.x == d.atoms[k].w.x);
  }
}

TEST_CASE("LAMMPS data file: the layout of LAMMPS's write_data is read", "[lammps_data]") {
  LammpsData d = read_lammps_data(write_text("good.data", kGood));
  REQUIRE(d.atoms.size() == 3);
  CHECK(d.hi.x == 0.04);
  CHECK(d.hi.z == 0.02);
  CHECK(d.atoms[1].diameter == 0.00105);
  CHECK(d.atoms[2].x.z == 0.004);
  // Velocities are matched by id, not by order
  CHECK(d.atoms[2].v.x == 0.5);
  CHECK(d.atoms[2].w.y == 10);
  CHECK(d.atoms[1].v.z == -1);
}

TEST_CASE("LAMMPS data file: malformed files are refused naming file and line", "[lammps_data]") {
  struct Bad {
    std::string from, to;  // a line of kGood replaced
    int line;              // the line the message must name
    std::string says;      // a fragment of the message
  };
  const Bad bad[] = {
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 2000 0.0111 0.01", 13, "7 or 10 columns"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 2000 0.0111 0.01 0.0005x 0 0 0", 13, "'0.0005x' is not a finite number"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 -0.00105 2000 0.0111 0.01 0.0005 0 0 0", 13, "diameter"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 0 0.0111 0.01 0.0005 0 0 0", 13, "density"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 2000 0.0111 0.01 0.05 0 0 0", 13, "outside the box"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "1 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", 13, "appears twice"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 2 0.00105 2000 0.0111 0.01 0.0005 0 0 0", 13, "atom type 2"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 2000 0.0111 0.01 0.0005 1 0 0", 13, "periodic images"},
      {"2 1 0.00105 2000 0.0111 0.01 0.0005 0 0 0", "2 1 0.00105 2000 nan 0.01 0.0005 0 0 0", 13, "not a finite number"},
      {"Atoms # sphere", "Atoms # atomic", 10, "only atom_style sphere"},
      {"0 0.04 ylo yhi", "0.04 0 ylo yhi", 7, "hi must be above lo"},
      {"1 atom types", "1 atom kinds", 4, "unknown header line"},
      {"Velocities", "Bonds", 16, "unknown section 'Bonds'"},
      {"3 0.5 0 -1 0 10 0", "4 0.5 0 -1 0 10 0", 19, "atom id 4, which is not in the Atoms section"},
      {"3 0.5 0 -1 0 10 0", "3 0.5 0 -1 0 10", 19, "7 columns"},
      {"3 atoms", "4 atoms", 20, "the header says 4 atoms, the Atoms section has 3"},
      {"3 atoms", "2 atoms", 14, "more atom lines than the 2 atoms"},
      {"0 0.02 zlo zhi", "", 10, "before the box line 'lo hi zlo zhi'"},
  };
  int k = 0;
  for (const Bad& b : bad) {
    std::string text = kGood;
    const std::size_t at = text.find(b.from + "\n");
    REQUIRE(at != std::string::npos);
    text.replace(at, b.from.size(), b.to);
    const std::string p = write_text("bad" + std::to_string(k++) + ".data", text);
    INFO(b.to);
    try {
      read_lammps_data(p);
      FAIL("accepted: " + b.to);
    } catch (const DataFileError& e) {
      const std::string m = e.what();
      INFO(m);
      CHECK(m.find(p + ":" + std::to_string(b.line) + ": ") == 0);
      CHECK(m.find(b.says) != std::string::npos);
    }
  }
  CHECK_THROWS_WITH(read_lammps_data(tmp_path("no_such.data")), Catch::Contains("no_such.data: cannot open"));
}

TEST_CASE("bench --pour: a tiny pour lands, the same at 1 and 2 threads, and reads back from its data file",
          "[lammps_data][bench]") {
  BenchOptions o;
  o.pour = true;
  o.granules = 500;
  o.steps = 1000;
  o.repeats = 1;
  o.threads = {1, 2};
  o.verbose = false;
  o.write_data = tmp_path("pour.data");
  BenchReport r = run_bench(o);
  CHECK(r.deterministic);  // same final state at 1 and 2 threads
  CHECK(r.granules == 500);
  CHECK(r.granules_end == 500);  // a closed box: none leaves
  // The start: every granule falls at 1 m/s, none touching (random insertion without overlap)
  const double m_total = 500 * 2000 * M_PI / 6 * 1e-9;  // kg, +-1.5 % over the sizes' mean cube
  CHECK(r.kinetic_energy_start == Approx(0.5 * m_total * 1.0).epsilon(0.03));
  CHECK(r.contacts_per_granule == 0);
  // 500 granules at solid fraction 0.15 in the 40 x 40 mm box: a column 1.1 mm high; in the 1.1 ms
  // run (1.1 mm of fall at 1 m/s) every granule reaches the floor, whose impacts at e = 0.5 leave a
  // quarter of the kinetic energy (gravity adds 1 % of it over the run). Granule-granule impacts take
  // more. So the energy ends well below half the start and above nothing.
  CHECK(r.kinetic_energy_end < 0.5 * r.kinetic_energy_start);
  CHECK(r.kinetic_energy_end > 0.01 * r.kinetic_energy_start);
  // The list is rebuilt when a granule may have moved one skin (0.1 mm) relative to the floor or to
  // another granule (Engine::rebuild_needed): the falling column moves together, so the floor sets
  // the pace, a build every 100 steps at 1 m/s at most (10 in the run, with the first); the impacts
  // slow the column, and the relative displacements of the landed granules then set it (measured: 5).
  // The displacement-only criterion (2 |u| <= skin) rebuilt every 50 steps at 1 m/s.
  REQUIRE(r.results.size() == 2);
  CHECK(r.results[0].builds_per_1000_steps >= 3);
  CHECK(r.results[0].builds_per_1000_steps <= 11);
  CHECK(r.results[0].neighbour_share > 0);
  CHECK(r.results[0].neighbour_share < 1);
  CHECK(r.results[0].particle_steps_per_s > 0);

  // The data file holds the start: read back into the bench, the same granules and the same energy
  LammpsData d = read_lammps_data(o.write_data);
  CHECK(d.atoms.size() == 500);
  for (const DataAtom& a : d.atoms) CHECK(a.v.z == -1.0);
  BenchOptions od;
  od.data_file = o.write_data;
  od.steps = 1000;
  od.repeats = 1;
  od.threads = {1};
  od.verbose = false;
  BenchReport rd = run_bench(od);
  CHECK(rd.granules == 500);
  CHECK(rd.kinetic_energy_start == Approx(r.kinetic_energy_start).epsilon(1e-12));
  // Same granules and physics, another order in memory: the same to rounding over 1100 steps
  CHECK(rd.kinetic_energy_end == Approx(r.kinetic_energy_end).epsilon(1e-6));
}
