// Measured datasets (dataset.h): the shipped ones load, a metric and a curve become channels, and every
// kind of bad data (unknown metric, a column the run does not write, units missing or wrong, an empty
// curve, a bad number, a missing case) is refused before anything runs, naming the file and the line;
// and what they are checked against covers what a real run writes.
#include <catch2/catch.hpp>

#include <tuple>
#include <omp.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "case_file.h"
#include "dataset.h"
#include "observer.h"
#include "runner.h"
#include "test_files.h"
#include "test_run.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

const std::string kRoot = TILEDEM_SOURCE_DIR;
const std::string kCase = kRoot + "/tests/inputs/small_press.yaml";

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// A dataset folder under the scratch area with `yaml` as its dataset.yaml (and, when given, points.csv).
fs::path dataset_dir(const std::string& name, const std::string& yaml, const std::string& points = "") {
  const fs::path d = test::scratch("dataset/" + name);
  write(d / "dataset.yaml", yaml);
  if (!points.empty()) write(d / "points.csv", points);
  return d;
}

// The head every test dataset shares: 4 lines, so that its first observable starts at line 5.
std::string head() {
  return "source: a test\n"
         "case: " + kCase + "\n"
         "set: ['pairs.*.kn_N_m=3000']\n"
         "observables:\n";
}

// A dataset of one curve observable of timeseries.csv, x `t_s`, y `y` in Pa, with points.csv `points`.
fs::path curve_dataset(const std::string& name, const std::string& y, const std::string& points) {
  return dataset_dir(name,
                     head() + "  - curve: {file: timeseries.csv, x: t_s, y: " + y + ", points: points.csv}\n"
                              "    unit: Pa\n    uncertainty: 1\n",
                     points);
}

// Every problem of a dataset that must fail, one per line.
std::string problems(const fs::path& dir) {
  try {
    load_dataset(dir.string());
  } catch (const CaseError& e) {
    std::string s;
    for (const CaseProblem& p : e.problems()) s += p.text() + "\n";
    return s;
  }
  FAIL("the dataset loaded but should not have: " << dir);
  return "";
}

}  // namespace

TEST_CASE("the shipped datasets load, with the paper's numbers in SI", "[dataset]") {
  const Dataset e = load_dataset(kRoot + "/assets/data/compression_modulus");
  REQUIRE(e.observables.size() == 1);
  CHECK(e.observables[0].metric == "compression_E_Pa");
  CHECK(e.observables[0].value == 45.4e6);  // paper §5.1.1
  CHECK(e.observables[0].uncertainty == 1.5e6);
  CHECK(e.deferred.empty());
  const Dataset f = load_dataset(kRoot + "/assets/data/shear_cell_friction/dataset.yaml");
  REQUIRE(f.observables.size() == 1);
  CHECK(f.observables[0].metric == "phi_lin_deg");
  CHECK(f.observables[0].value == 31.5);  // paper §5.1.2
  CHECK(f.deferred.empty());
  // paper §5.1.2: 26° on AISI 304 steel, 25° on float glass (the plate's material set); §5.1.3: 32°
  for (auto [dir, metric, value] : {std::tuple<const char*, const char*, double>{"wall_friction_steel", "phi_w_deg", 26},
                                    {"wall_friction_glass", "phi_w_deg", 25},
                                    {"repose_angle", "repose_deg", 32}}) {
    INFO(dir);
    const Dataset d = load_dataset(kRoot + "/assets/data/" + dir);
    REQUIRE(d.observables.size() == 1);
    CHECK(d.observables[0].metric == metric);
    CHECK(d.observables[0].value == value);
    CHECK(d.observables[0].uncertainty == 1.0);
    CHECK(d.deferred.empty());  // the case's observers declare the metric
  }
  CHECK(load_dataset(kRoot + "/assets/data/wall_friction_glass").overrides ==
        std::vector<std::string>{"walls.1.material=float_glass"});
}

TEST_CASE("a metric and a curve make one channel per value, with the curve's x as a control", "[dataset]") {
  const fs::path d = dataset_dir("good",
                                 head() +
                                     "  - {metric: compression_E_Pa, value: 1.0e6, uncertainty: 5.0e4, unit: Pa}\n"
                                     "  - name: loading\n"
                                     "    curve: {file: timeseries.csv, x: t_s, y: punch_pressure_Pa, points: points.csv}\n"
                                     "    unit: Pa\n"
                                     "    uncertainty: 100\n",
                                 "t_s,punch_pressure_Pa\n0.2,5000\n0.3,8000\n");
  const Dataset ds = load_dataset(d.string());
  CHECK(ds.name == "good");
  CHECK(ds.overrides == std::vector<std::string>{"pairs.*.kn_N_m=3000"});
  const std::vector<Channel> ch = dataset_channels({ds});
  REQUIRE(ch.size() == 3);
  CHECK(ch[0].id == "good/compression_E_Pa");
  CHECK(ch[1].id == "good/loading@t_s=0.2");
  CHECK(ch[2].measured == 8000);
  CHECK(ch[2].uncertainty == 100);
  CHECK(ch[2].controls.at("t_s") == 0.3);
  CHECK(ds.observables[1].branch.empty());
}

TEST_CASE("an observable's branch of a load cycle: loading or unloading, anything else refused at its line", "[dataset]") {
  const std::string curve = "  - curve: {file: timeseries.csv, x: t_s, y: punch_pressure_Pa, points: points.csv}\n"
                            "    unit: Pa\n    uncertainty: 100\n";
  const std::string pts = "t_s,punch_pressure_Pa\n0.2,5000\n";
  const Dataset ds = load_dataset(dataset_dir("branch", head() + curve + "    branch: unloading\n", pts).string());
  CHECK(ds.observables[0].branch == "unloading");
  const fs::path bad = dataset_dir("badbranch", head() + curve + "    branch: reloading\n", pts);
  const std::string p = problems(bad);
  CHECK_THAT(p, Catch::Contains("dataset.yaml:8:"));
  CHECK_THAT(p, Catch::Contains("reloading"));
  CHECK_THAT(p, Catch::Contains("unloading"));
}

TEST_CASE("bad data is refused with the file and the line", "[dataset]") {
  SECTION("unknown metric, with the nearest one") {
    const fs::path d = dataset_dir("metric", head() + "  - {metric: compression_E_Pz, value: 1, uncertainty: 1, unit: Pa}\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains((d / "dataset.yaml").string() + ":5:"));
    CHECK_THAT(p, Catch::Contains("unknown metric `compression_E_Pz`"));
    CHECK_THAT(p, Catch::Contains("did you mean `compression_E_Pa`"));
  }
  SECTION("a column the run does not write") {
    const fs::path d = curve_dataset("column", "punch_pressure_kPa", "t_s,punch_pressure_kPa\n0.1,1\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("dataset.yaml:5:"));
    CHECK_THAT(p, Catch::Contains("`timeseries.csv` has no column `punch_pressure_kPa`"));
  }
  SECTION("a column of a wall the case does not have") {
    const fs::path d = curve_dataset("wall", "lid_pressure_Pa", "t_s,lid_pressure_Pa\n0.1,1\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("`timeseries.csv` has no column `lid_pressure_Pa`, did you mean `box_pressure_Pa`?"));
    CHECK_THAT(p, Catch::Contains("`punch_pressure_Pa`"));  // in the list of its columns
  }
  SECTION("a CSV file that no observer of the case writes is checked after the first run, not refused") {
    const fs::path d = dataset_dir("file", head() + "  - curve: {file: density_map.csv, x: x_m, y: areal_density_kg_m2, points: points.csv}\n"
                                                    "    unit: kg_m2\n    uncertainty: 1\n",
                                   "x_m,areal_density_kg_m2\n0.1,1\n");
    const Dataset ds = load_dataset(d.string());
    CHECK(ds.deferred == std::vector<std::string>{"density_map.csv:x_m", "density_map.csv:areal_density_kg_m2"});
  }
  SECTION("units missing") {
    const fs::path d = dataset_dir("nounit", head() + "  - {metric: compression_E_Pa, value: 1, uncertainty: 1}\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("dataset.yaml:5:"));
    CHECK_THAT(p, Catch::Contains("unit"));
  }
  SECTION("a unit that is not the metric's") {
    const fs::path d = dataset_dir("wrongunit", head() + "  - {metric: compression_E_Pa, value: 45.4, uncertainty: 1.5, unit: MPa}\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("dataset.yaml:5:"));
    CHECK_THAT(p, Catch::Contains("unit `MPa`"));
    CHECK_THAT(p, Catch::Contains("values are SI"));
  }
  SECTION("an empty curve") {
    const fs::path d = curve_dataset("empty", "punch_pressure_Pa", "# measured\nt_s,punch_pressure_Pa\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains((d / "points.csv").lexically_normal().string() + ":2:"));
    CHECK_THAT(p, Catch::Contains("the curve has no points"));
  }
  SECTION("a number that is not one, in the points file") {
    const fs::path d = curve_dataset("badnumber", "punch_pressure_Pa", "t_s,punch_pressure_Pa\n0.1,1\n0.2,lots\n");
    CHECK_THAT(problems(d), Catch::Contains("points.csv:3: `punch_pressure_Pa`: `lots` is not a finite number"));
  }
  SECTION("a metric without its uncertainty") {
    const fs::path d = dataset_dir("nosigma", head() + "  - {metric: compression_E_Pa, value: 1.0e6, unit: Pa}\n");
    CHECK_THAT(problems(d), Catch::Contains("needs its standard `uncertainty`"));
  }
  SECTION("a dataset that is not there") {
    const std::string missing = (test::scratch("dataset/none") / "nothing").string();
    try {
      load_dataset(missing);
      FAIL("loaded");
    } catch (const CaseError& e) {
      CHECK_THAT(e.problems()[0].text(), Catch::StartsWith(missing + ": cannot read the dataset: "));
    }
  }
  SECTION("a case file that does not exist") {
    const fs::path d = dataset_dir("nocase", "source: a test\ncase: no_such_case.yaml\nobservables:\n"
                                             "  - {metric: compression_E_Pa, value: 1, uncertainty: 1, unit: Pa}\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("dataset.yaml:2:"));
    CHECK_THAT(p, Catch::Contains("the case file `no_such_case.yaml` does not exist"));
  }
  SECTION("an override the case refuses, at its line of dataset.yaml") {
    const fs::path d = dataset_dir("badset", "source: a test\ncase: " + kCase + "\nset: ['pairs.*.kn_Nm=3000']\nobservables:\n"
                                             "  - {metric: compression_E_Pa, value: 1, uncertainty: 1, unit: Pa}\n");
    const std::string p = problems(d);
    CHECK_THAT(p, Catch::Contains("dataset.yaml:3:"));
    CHECK_THAT(p, Catch::Contains("kn_Nm"));
  }
}

TEST_CASE("every metric and CSV column of a real run is declared by the runner or its observers", "[dataset]") {
  // The small servo compression case (a few seconds): what the datasets are checked against
  // (declared_outputs) must cover what a run writes, else a valid dataset would be refused.
  const fs::path out = test::scratch("calibrate_declared");
  std::ostringstream log;
  RunOptions ro = test::quiet_run_options(out, log);
  omp_set_num_threads(1);
  const CaseConfig cfg = load_case(kCase, {"pairs.*.kn_N_m=2000"});
  Runner r(cfg, ro);
  const RunResult res = r.run();
  INFO(res.message);
  REQUIRE(res.status == RunStatus::completed);
  CHECK(test::check_outputs_declared(cfg, out, true) > 10);
}

TEST_CASE("a run's values of a dataset: metrics, curves interpolated at the measured x, deferred names checked", "[dataset]") {
  const fs::path d = dataset_dir("values",
                                 head() +
                                     "  - {metric: compression_E_Pa, value: 1.0e6, uncertainty: 5.0e4, unit: Pa}\n"
                                     "  - curve: {file: timeseries.csv, x: t_s, y: punch_pressure_Pa, points: points.csv}\n"
                                     "    unit: Pa\n"
                                     "    uncertainty: 100\n"
                                     "  - curve: {file: other.csv, x: x_m, y: y_Pa, points: other.csv}\n"
                                     "    unit: Pa\n"
                                     "    uncertainty: 1\n",
                                 "t_s,punch_pressure_Pa\n0.15,0\n0.35,0\n0.9,0\n");
  write(d / "other.csv", "x_m,y_Pa\n1,1\n");
  const Dataset ds = load_dataset(d.string());
  CHECK(ds.deferred == std::vector<std::string>{"other.csv:x_m", "other.csv:y_Pa"});
  // A run folder: timeseries.csv with a linear pressure in t (and a row with an empty field, left out)
  const fs::path run = test::scratch("dataset/values_run");
  write(run / "timeseries.csv", "t_s,punch_pressure_Pa\n0.1,1000\n0.2,2000\n0.3,\n0.4,4000\n0.5,5000\n");
  write(run / "other.csv", "x_m,z_Pa\n1,2\n");
  std::vector<std::string> why;
  const std::vector<double> v = simulated_values(ds, run.string(), {{"compression_E_Pa", 2.5e6}}, why);
  REQUIRE(v.size() == 5);
  CHECK(v[0] == 2.5e6);
  CHECK(v[1] == Approx(1500));  // between 0.1 and 0.2
  CHECK(v[2] == Approx(3500));  // between 0.2 and 0.4 (0.3 has no pressure)
  CHECK(std::isnan(v[3]));      // outside the run's range
  CHECK(std::isnan(v[4]));      // other.csv has no y_Pa
  REQUIRE(why.size() == 2);
  CHECK_THAT(why[0], Catch::Contains("t_s = 0.9 is outside the run's range [0.1, 0.5]"));
  CHECK_THAT(why[1], Catch::Contains("other.csv has no column `y_Pa`"));
  // The deferred names against the run: x_m is there, y_Pa is not (with the nearest)
  const std::vector<CaseProblem> p = check_run_outputs(ds, run.string(), {{"compression_E_Pa", 2.5e6}});
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0].text(), Catch::Contains("dataset.yaml:9: observables[2].curve: `other.csv` of the first completed run has no column `y_Pa`, did you mean `z_Pa`?"));
}
