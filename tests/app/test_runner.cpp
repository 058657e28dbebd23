// The runner on tiny cases (a few hundred granules, a few thousand steps): a run completes with every
// output and its VTK reads back with VTK's own reader; a run stopped at a checkpoint and restarted is
// bit-identical to an uninterrupted one (granules and CSV rows); a runaway granule ends the run as
// "failed" with the outputs kept; the time-step checks accept dt just below the stability limit and
// refuse an absurd stiffness with the limit in the message.
//
// The runs use one OpenMP thread: with 300 granules a step is a few microseconds, and on shared CI
// cores every parallel region of a 2-thread run can wait a scheduler slice for a descheduled thread
// (measured: 4.6 s on 1 thread, 430 s on 2 busy cores). Results do not depend on the thread count
// (tests/engine), so one thread tests the same thing.
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "test_files.h"
#include "case_file.h"
#include "contact_model.h"
#include "csv_writer.h"
#include "engine.h"
#include "plot.h"
#include "runner.h"
#include "test_run.h"

using namespace tiledem;
using tiledem::test::scratch;
using tiledem::test::slurp;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A 6 x 6 mm open box, 300 granules of 0.6-0.8 mm poured in two batches (the region holds about 200),
// a servo plane punch that presses to 200 Pa and lifts to 20 Pa once, then a strike-off.
struct Tiny {
  std::string extra;                       // YAML appended at the root
  std::string kn = "400";                  // granule-granule stiffness, N/m
  std::string velocity = "[0, 0, -0.1]";   // source velocity, m/s
  std::string start = "0";                 // source start, s
};
std::string tiny_case(const Tiny& c = {}) {
  return R"(materials:
  - {name: granule, density_kg_m3: 1650}
  - {name: steel}
pairs:
  - {materials: [granule, granule], kn_N_m: )" + c.kn + R"(, restitution: 0.5, friction: 0.5, rolling_friction: 0.1,
     rolling_damping_ratio: 0.3}
  - {materials: [granule, steel], kn_N_m: 400, restitution: 0.5, friction: 0.3}
sieve: {sizes_m: [0.0006, 0.0008], passing_percent: [0, 100]}
sources:
  - {name: feed, material: granule, lo_m: [0.0005, 0.0005, 0.0025], hi_m: [0.0055, 0.0055, 0.0075], count: 300,
     packing_fraction: 0.3, velocity_m_s: )" + c.velocity + ", start_s: " + c.start + R"(, seed: 11}
walls:
  - {name: box, kind: box, material: steel, lo_m: [0, 0, 0], hi_m: [0.006, 0.006, 0.02], open_top: true}
  - name: punch
    kind: plane
    material: steel
    point_m: [0, 0, 0.0085]
    normal: [0, 0, -1]
    pressure_area_m2: 3.6e-5
    motion: {kind: servo, direction: [0, 0, -1], speed_m_s: 0.2, target_high_Pa: 200, target_low_Pa: 20, cycles: 1}
stages:
  - {name: fill, kind: fill, sources: [feed], max_duration_s: 0.03}
  - {name: settle, kind: settle, ke_per_granule_J: 1.0e-11, max_duration_s: 0.02}
  - {name: press, kind: compress, walls: [punch], max_duration_s: 0.05}
  - {name: strike, kind: strike_off, strike_height_m: 0.0025}
output: {dir: unused, vtk_every_s: 0.01, csv_every_s: 0.001, checkpoint_every_s: 0.01}
domain: {lo_m: [-0.001, -0.001, -0.001], hi_m: [0.007, 0.007, 0.02]}
)" + c.extra;
}

// The dataset files a .pvd lists, in order.
std::vector<std::string> pvd_files(const fs::path& pvd) {
  std::vector<std::string> r;
  const std::string text = slurp(pvd);
  for (std::size_t a = text.find("file=\""); a != std::string::npos; a = text.find("file=\"", a)) {
    a += 6;
    r.push_back(text.substr(a, text.find('"', a) - a));
  }
  return r;
}

CaseConfig load(const std::string& yaml) { return load_case_from_string(yaml, "tiny.yaml", TILEDEM_SOURCE_DIR); }

RunOptions quiet(const fs::path& out, std::ostream& log) {
  RunOptions o = test::quiet_run_options(out, log);
  o.sdf_cache_dir = (fs::path(TILEDEM_BINARY_DIR) / "test_app_out" / "sdf-cache").string();
  o.case_fingerprint = 42;
  return o;
}

// Run read_vtk.py on `file`; the parsed JSON (null when it failed, with the reason in `err`).
json read_back(const fs::path& file, std::string& err) {
  const std::string cmd = "/usr/bin/python3 '" + std::string(TILEDEM_SOURCE_DIR) + "/tests/app/read_vtk.py' '" +
                          file.string() + "' 2>&1";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return nullptr;
  std::string out;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  if (::pclose(pipe) != 0) {
    err = out;
    return nullptr;
  }
  return json::parse(out);
}

// Granule state sorted by id, for bitwise comparison.
struct Snapshot {
  std::vector<std::int64_t> id;
  std::vector<Vec3> x, v, w;
};
Snapshot snapshot(const Engine& e) {
  const Particles& p = e.particles();
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  Snapshot s;
  for (std::size_t i : order) {
    s.id.push_back(p.id[i]);
    s.x.push_back(p.x[i]);
    s.v.push_back(p.v[i]);
    s.w.push_back(p.w[i]);
  }
  return s;
}

// One OpenMP thread for the lifetime of the guard.
struct OneThread {
  int before = omp_get_max_threads();
  OneThread() { omp_set_num_threads(1); }
  ~OneThread() { omp_set_num_threads(before); }
};

bool bitwise_equal(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0);
}

}  // namespace

TEST_CASE("a tiny case runs to the end and writes every output, readable by VTK", "[runner]") {
  OneThread one_thread;
  const fs::path out = scratch("runner/complete");
  std::ostringstream log;
  RunOptions o = quiet(out, log);
  o.plots = gnuplot_available();
  Runner r(load(tiny_case()), o);
  RunResult res = r.run();
  INFO(log.str());
  REQUIRE(res.status == RunStatus::completed);

  // Stages as the case says; the servo did its cycle and the fill inserted everything
  REQUIRE(res.summary.stages.size() == 4);
  CHECK(res.summary.stages[0].end_reason == "all granules inserted");
  CHECK(res.summary.stages[2].end_reason == "servo cycles done");
  CHECK(res.summary.granules_inserted == 300);
  const std::int64_t n = static_cast<std::int64_t>(r.engine().particles().size());
  CHECK(res.summary.granules_final == n);
  CHECK(res.summary.granules_removed == 300 - n);
  CHECK(n < 300);  // the strike-off at 2.5 mm removed the top of the ~3 mm bed
  for (std::size_t i = 0; i < r.engine().particles().size(); ++i) CHECK(r.engine().particles().x[i].z <= 0.0025 + 1e-3);
  CHECK(log.str().find("source 'feed': 300 granules") != std::string::npos);

  // Files
  for (const char* f : {"timeseries.csv", "summary.json", "granules.pvd", "walls.pvd", "checkpoint.state",
                        "granules_000000.vtp", "walls_000000.vtp"})
    CHECK(fs::exists(out / f));
  json summary = json::parse(slurp(out / "summary.json"));
  CHECK(summary["status"] == "completed");
  CHECK(summary["granules_final"] == n);
  CHECK(summary["metrics"]["punch_cycles_done"] == 1.0);

  // The CSV: one row per millisecond and at stage ends; the punch pressure peak lasts a few steps
  // (the servo reverses at once), so the rows see part of it and the summary all of it
  CsvTable t = read_csv((out / "timeseries.csv").string());
  CHECK(t.skipped_lines.empty());
  REQUIRE(t.rows.size() > 50);
  const std::size_t kp = t.column("punch_pressure_Pa"), kz = t.column("punch_z_m");
  double pmax = 0;
  for (const auto& row : t.rows) pmax = std::max(pmax, row[kp]);
  CHECK(pmax > 10);
  CHECK(summary["metrics"]["punch_peak_pressure_Pa"] >= 200.0);
  CHECK(t.rows.back()[t.column("granules")] == n);
  CHECK(t.rows.front()[kz] == Approx(0.0));  // the servo's displacement from its placed pose

  // VTK read back by VTK: every frame of the series, the last one with the final granules
  std::string err;
  json pvd = read_back(out / "granules.pvd", err);
  INFO(err);
  REQUIRE(pvd != nullptr);
  REQUIRE(pvd["datasets"].size() >= 5);
  CHECK(pvd["datasets"].back()["points"] == n);
  const std::vector<std::string> wall_frames = pvd_files(out / "walls.pvd");
  REQUIRE(wall_frames.size() == pvd["datasets"].size());
  json walls = read_back(out / wall_frames.back(), err);
  REQUIRE(walls != nullptr);
  CHECK(walls["polys"] == 12);  // five box faces and the punch patch, two triangles each
  CHECK(walls["field_data"]["wall_names"]["values"].size() == 6);

  if (o.plots) {
    CHECK(res.picture == (out / "granules_section.png").string());
    CHECK(fs::exists(out / "kinetic_energy.png"));
    CHECK(fs::exists(out / "punch_compression.png"));
  }
}

TEST_CASE("a run stopped at a checkpoint and restarted is bit-identical to an uninterrupted one", "[runner][restart]") {
  OneThread one_thread;
  // In vacuum, and in air moving across the box (drag and buoyancy, src/engine/fluid.h)
  Tiny t;
  const std::string variant = GENERATE(as<std::string>{}, "vacuum", "air");
  if (variant == "air") t.extra = "air: {drag: schiller_naumann, velocity_m_s: [0.05, 0, 0.02]}\n";
  INFO(variant);
  const CaseConfig cfg = load(tiny_case(t));
  const fs::path a = scratch("runner/uninterrupted_" + variant);
  std::ostringstream log;
  Runner ra(cfg, quiet(a, log));
  REQUIRE(ra.run().status == RunStatus::completed);
  const Snapshot sa = snapshot(ra.engine());

  // Stop in the fill stage (t = 0.01 s, between the insertion batches) and in the compression
  // (t = 0.05 s, the servo moving), as a kill right after a checkpoint would
  for (int stop_after : {1, 5}) {
    INFO("stopped after checkpoint " << stop_after);
    const fs::path b = scratch("runner/restarted_" + variant + "_" + std::to_string(stop_after));
    {
      RunOptions o = quiet(b, log);
      o.stop_after_checkpoints = stop_after;
      Runner rb(cfg, o);
      RunResult res = rb.run();
      REQUIRE(res.status == RunStatus::stopped);
      CHECK(rb.engine().time() == Approx(0.01 * stop_after).margin(1e-5));
    }
    RunOptions o = quiet(b, log);
    o.restart = true;
    Runner rc(cfg, o);
    RunResult res = rc.run();
    REQUIRE(res.status == RunStatus::completed);

    // The same granules, bit for bit, and the same rows and frames
    const Snapshot sc = snapshot(rc.engine());
    CHECK(sa.id == sc.id);
    CHECK(bitwise_equal(sa.x, sc.x));
    CHECK(bitwise_equal(sa.v, sc.v));
    CHECK(bitwise_equal(sa.w, sc.w));
    CHECK(ra.engine().steps() == rc.engine().steps());
    CHECK(slurp(a / "timeseries.csv") == slurp(b / "timeseries.csv"));
    CHECK(slurp(a / "granules.pvd") == slurp(b / "granules.pvd"));
    CHECK(slurp(a / "walls.pvd") == slurp(b / "walls.pvd"));
    const std::vector<std::string> frames = pvd_files(a / "granules.pvd");
    REQUIRE(frames.size() >= 5);
    for (const std::string& f : frames) CHECK(slurp(a / f) == slurp(b / f));
    json sum = json::parse(slurp(b / "summary.json"));
    CHECK(sum["status"] == "completed");
    CHECK(sum["steps"] == ra.engine().steps());
  }
}

TEST_CASE("a restart refuses a missing checkpoint and a changed case", "[runner][restart]") {
  OneThread one_thread;
  const fs::path d = scratch("runner/refusals");
  std::ostringstream log;
  RunOptions o = quiet(d, log);
  o.restart = true;
  REQUIRE_THROWS_AS(Runner(load(tiny_case()), o), ConfigError);
  try {
    Runner r(load(tiny_case()), o);
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("no checkpoint") != std::string::npos);
  }

  // A checkpoint from this case, then the same folder with another case text
  RunOptions first = quiet(d, log);
  first.stop_after_checkpoints = 1;
  REQUIRE(Runner(load(tiny_case()), first).run().status == RunStatus::stopped);
  o.case_fingerprint = 43;
  try {
    Runner r(load(tiny_case()), o);
    FAIL("a changed case was accepted");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("changed since the checkpoint") != std::string::npos);
  }
}

TEST_CASE("a runaway granule ends the run as failed, naming it, and keeps the outputs", "[runner][blowup]") {
  OneThread one_thread;
  // 500 m/s down: 2.4 mm per step against a 0.3 mm radius
  const fs::path out = scratch("runner/blowup");
  std::ostringstream log;
  Tiny c;
  c.velocity = "[0, 0, -500]";
  c.start = "0.001";
  Runner r(load(tiny_case(c)), quiet(out, log));
  RunResult res = r.run();
  REQUIRE(res.status == RunStatus::failed);
  CHECK(res.blow_up);
  CHECK(res.message.find("granule id") != std::string::npos);
  CHECK(res.message.find("time step") != std::string::npos);
  json summary = json::parse(slurp(out / "summary.json"));
  CHECK(summary["status"] == "failed");
  CHECK(summary["message"] == res.message);
  CHECK(summary["stages"].back()["end_reason"] == "not finished");
  // What was written before stays readable
  std::string err;
  json pvd = read_back(out / "granules.pvd", err);
  INFO(err);
  REQUIRE(pvd != nullptr);
  CHECK(pvd["datasets"].size() >= 1);
  CHECK(read_csv((out / "timeseries.csv").string()).rows.size() >= 1);
}

TEST_CASE("an explicit time step just below the stability limit is accepted, one above it refused", "[runner][dt]") {
  // The limit the runner uses: the stiffest pair with the smallest, lightest granule of the sieve
  CaseConfig cfg = load(tiny_case());
  ContactModel model(cfg.materials, cfg.pairs, cfg.law, cfg.file);
  const double r_min = 0.0003, m_min = 1650 * 4.0 / 3.0 * M_PI * r_min * r_min * r_min;
  const double limit = Engine::time_step_info(model, r_min, m_min, 1.0).stable_limit;
  REQUIRE(limit > 0);
  std::ostringstream log;
  {
    char yaml[64];
    std::snprintf(yaml, sizeof yaml, "time_step: {dt_s: %.17g}\n", 0.999 * limit);
    Runner r(load(tiny_case({yaml})), quiet(scratch("runner/dt_ok"), log));
    CHECK(r.time_step() == 0.999 * limit);
  }
  {
    char yaml[64];
    std::snprintf(yaml, sizeof yaml, "time_step: {dt_s: %.17g}\n", 1.001 * limit);
    CHECK_THROWS_AS(Runner(load(tiny_case({yaml})), quiet(scratch("runner/dt_above"), log)), ConfigError);
  }
  // An absurd stiffness with a fixed dt: refused, with the limit in the message
  Tiny c;
  c.extra = "time_step: {dt_s: 1.0e-6}\n";
  c.kn = "1.0e12";
  CaseConfig stiff = load(tiny_case(c));
  ContactModel stiff_model(stiff.materials, stiff.pairs, stiff.law, stiff.file);
  const double stiff_limit = Engine::time_step_info(stiff_model, r_min, m_min, 1.0).stable_limit;
  char lim[32];
  std::snprintf(lim, sizeof lim, "%.4g", stiff_limit);
  try {
    Runner r(stiff, quiet(scratch("runner/dt_stiff"), log));
    FAIL("dt = 1e-6 s was accepted with k = 1e12 N/m");
  } catch (const ConfigError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find("stability limit " + std::string(lim) + " s") != std::string::npos);
    CHECK(std::string(e.what()).find("tiny.yaml: time_step.dt_s") == 0);
  }
}

TEST_CASE("a source that follows a moving wall fills the wall's box where it is now (a hopper over a feed shoe)", "[runner][fill]") {
  // An open box 6 mm square moving along x at 0.2 m/s (10 mm in 0.05 s), a source box inside it that
  // follows it. 200 granules of 0.6-0.8 mm want a solid fraction of 0.36 of the 5 x 5 x 4 mm source box,
  // more than its packing_fraction 0.3: they go in over several batches (one every 0.01 s), the later
  // ones where the box has moved to. At the end every granule must be inside the moved box (its
  // x from 10 to 16 mm, allowing a granule's radius and its overlap with a wall: 0.5 mm). A source box
  // left where it was given would put the batches after the first at x 0.5-5.5 mm, behind the moving
  // box's back wall (an infinite plane): those granules would be pushed along in front of it, outside the
  // box, or blow up.
  OneThread one_thread;
  const std::string yaml = R"(materials:
  - {name: granule, density_kg_m3: 1650}
  - {name: steel}
pairs:
  - {materials: [granule, granule], kn_N_m: 400, restitution: 0.5, friction: 0.5}
  - {materials: [granule, steel], kn_N_m: 400, restitution: 0.5, friction: 0.3}
sieve: {sizes_m: [0.0006, 0.0008], passing_percent: [0, 100]}
sources:
  - {name: hopper, material: granule, lo_m: [0.0005, 0.0005, 0.002], hi_m: [0.0055, 0.0055, 0.006], count: 200,
     packing_fraction: 0.3, follows: box, seed: 11}
walls:
  - name: box
    kind: box
    material: steel
    lo_m: [0, 0, 0]
    hi_m: [0.006, 0.006, 0.02]
    open_top: true
    motion: {kind: waypoints, times_s: [0, 0.05], positions_m: [[0, 0, 0], [0.01, 0, 0]]}
stages:
  - {name: fill, kind: fill, walls: [box], sources: [hopper], duration_s: 0.05}
output: {dir: unused, vtk_every_s: 0.05, csv_every_s: 0.01}
domain: {lo_m: [-0.001, -0.001, -0.001], hi_m: [0.02, 0.007, 0.02]}
)";
  const fs::path out = scratch("runner/follows");
  std::ostringstream log;
  Runner r(load(yaml), quiet(out, log));
  const RunResult res = r.run();
  INFO(log.str());
  REQUIRE(res.status == RunStatus::completed);
  CHECK(res.summary.granules_inserted == 200);
  CHECK(log.str().find("source 'hopper': 200 granules") != std::string::npos);
  const Particles& p = r.engine().particles();
  REQUIRE(p.size() == 200);
  double xmin = 1, xmax = -1;
  for (std::size_t i = 0; i < p.size(); ++i) xmin = std::min(xmin, p.x[i].x), xmax = std::max(xmax, p.x[i].x);
  CHECK(xmin > 0.010);
  CHECK(xmax < 0.016);

  // Bad input: a wall the case does not have, or one without a motion, named with the key
  auto refused = [](const std::string& y) {
    try {
      load(y);
    } catch (const CaseError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string bad = yaml;
  bad.replace(bad.find("follows: box"), 12, "follows: shoe");
  CHECK_THAT(refused(bad), Catch::Contains("sources[0].follows") && Catch::Contains("shoe"));
  bad = yaml;
  bad.replace(bad.find("    motion: {"), bad.find("stages:") - bad.find("    motion: {"), "");
  bad.replace(bad.find("walls: [box], "), 14, "");
  CHECK_THAT(refused(bad), Catch::Contains("follows wall `box`, which has no motion"));
}
