// tiledem calibrate (calibrate.h) around its numerical core: the --params ranges, and the whole
// command on a model whose answer is known, run through the sweep's job runner with a stand-in for
// `tiledem run` (a shell script writing summary.json from an analytic E(k)) that also blows up and
// hangs in parts of the range, so that failed and timed-out runs are recorded and left out of the fit.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calibrate.h"
#include "case_file.h"
#include "dataset.h"
#include "format.h"
#include "test_files.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {
const std::string kRoot = TILEDEM_SOURCE_DIR;
const std::string kCase = kRoot + "/tests/inputs/small_press.yaml";
}  // namespace

TEST_CASE("calibration parameter ranges (--params): linear and log, refused with the argument named", "[calibrate]") {
  const CalibrationParameter p = parse_calibration_parameter("pairs.0.friction=[0.2, 0.8]");
  CHECK(p.key == "pairs.0.friction");
  CHECK_FALSE(p.log);
  CHECK(p.value(0.5) == Approx(0.5));
  CHECK(p.unit(0.35) == Approx(0.25));
  const CalibrationParameter q = parse_calibration_parameter("pairs.*.kn_N_m=log[1000,8000]");
  CHECK(q.log);
  CHECK(q.value(1.0 / 3.0) == Approx(2000));  // 1000 * 8^(1/3)
  CHECK(q.unit(2000) == Approx(1.0 / 3.0));
  CHECK(q.slope(1.0 / 3.0) == Approx(2000 * std::log(8.0)));
  CHECK_THROWS_WITH(parse_calibration_parameter("pairs.0.friction"), Catch::Contains("--params pairs.0.friction: expected key.path=[lo,hi]"));
  CHECK_THROWS_WITH(parse_calibration_parameter("k=[1]"), Catch::Contains("two bounds"));
  CHECK_THROWS_WITH(parse_calibration_parameter("k=[2,1]"), Catch::Contains("lower bound must be below"));
  CHECK_THROWS_WITH(parse_calibration_parameter("k=[a,1]"), Catch::Contains("finite numbers"));
  CHECK_THROWS_WITH(parse_calibration_parameter("k=log[0,1]"), Catch::Contains("bounds > 0"));
  CHECK_THROWS_WITH(parse_calibration_parameter("k=0.2,0.8"), Catch::Contains("`[lo,hi]` or `log[lo,hi]`"));
}

TEST_CASE("calibrate recovers k from an analytic E(k), with failed and timed-out runs left out", "[calibrate]") {
  // The stand-in for `tiledem run`: E = 1000 k^0.8 Pa (k in N/m); k > 5600 N/m "blows up" (exit 3, as
  // tiledem's blow-up), k < 1420 N/m hangs (killed by --run-timeout). With k in log[1000, 8000] and a
  // first batch of 6 Latin-hypercube points (one in each sixth of the log range), exactly one point lies
  // above 1000 * 8^(5/6) = 5657 and one below 1000 * 8^(1/6) = 1414: one failure, one timeout.
  const fs::path dir = test::scratch("calibrate_analytic");
  const fs::path exe = dir / "fake_tiledem.sh";
  std::ofstream(exe) << R"(#!/bin/bash
shift 2
k=""; out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --set) case "$2" in 'pairs.*.kn_N_m='*) k=${2#*=};; esac; shift 2;;
    --out) out=$2; shift 2;;
    *) shift;;
  esac
done
mkdir -p "$out"
if awk -v k="$k" 'BEGIN { exit !(k < 1420) }'; then exec sleep 60; fi
if awk -v k="$k" 'BEGIN { exit !(k > 5600) }'; then
  echo "tiledem: error: the run blew up at k = $k"
  printf '{"status": "failed", "message": "blew up", "metrics": {}}\n' > "$out/summary.json"
  exit 3
fi
E=$(awk -v k="$k" 'BEGIN { printf "%.17g", 1000 * k^0.8 }')
printf '{"status": "completed", "metrics": {"compression_E_Pa": %s}}\n' "$E" > "$out/summary.json"
)";
  fs::permissions(exe, fs::perms::owner_all);
  // The dataset: E at k* = 2000 N/m, uncertainty 1 %
  const double k_true = 2000, e_true = 1000 * std::pow(k_true, 0.8), sigma = 0.01 * e_true;
  fs::create_directories(dir / "ds");
  std::ofstream(dir / "ds" / "dataset.yaml") << "source: analytic, E = 1000 k^0.8\ncase: " << kCase
                                             << "\nobservables:\n  - {metric: compression_E_Pa, value: "
                                             << fmtv("%.17g", e_true) << ", uncertainty: " << fmtv("%.17g", sigma)
                                             << ", unit: Pa}\n";
  CalibrateOptions o;
  o.datasets = {(dir / "ds").string()};
  o.params = {"pairs.*.kn_N_m=log[1000,8000]"};
  o.out_dir = (dir / "out").string();
  o.budget = 8;
  o.refine = 0.25;  // 6 + 2
  o.jobs = 2;
  o.run_timeout_s = 1;
  o.plots = false;
  o.exe = exe.string();
  std::ostringstream log;
  REQUIRE(run_calibrate_command(o, log) == 0);
  INFO(log.str());
  const nlohmann::json j = nlohmann::json::parse(test::slurp(dir / "out" / "calibration.json"));
  const auto& p = j["parameters"][0];
  const double k = p["value"], sd = p["sd"];
  // The exact answer: k* (the surrogate of a smooth power law on 6 completed runs is far more exact
  // than sigma, so within 0.5 % of k*, a fifth of the sd below); its standard deviation
  // sigma / (dE/dk) = 0.01 k* / 0.8 = 25 N/m (Laplace on a linearised model), within 15 % (the
  // curvature of E(k) over one sd is below 1 %; a covariance of H^-1 instead of 2 H^-1 is 29 % off:
  // 17.7 N/m, seen when broken so). Measured: k = 2000.004 N/m, sd 24.99 N/m.
  CHECK(k == Approx(k_true).epsilon(0.005));
  CHECK(sd == Approx(0.01 * k_true / 0.8).epsilon(0.15));
  const auto& s = j["simulations"];
  CHECK(s["runs"] == 8);
  CHECK(s["failed"] == 1);
  CHECK(s["timed_out"] == 1);
  CHECK(s["completed"] == 6);
  const std::string runs_csv = test::slurp(dir / "out" / "runs.csv");
  CHECK_THAT(runs_csv, Catch::Contains("blew up"));
  CHECK_THAT(runs_csv, Catch::Contains("timed out"));
  const std::string report = test::slurp(dir / "out" / "report.md");
  CHECK_THAT(report, Catch::Contains("## Fitted parameters"));
  CHECK_THAT(report, Catch::Contains("8 runs: 6 completed, 1 failed, 1 timed out"));

  // Again: the completed runs are kept, the failed and timed-out ones are tried again (and fail again)
  std::ostringstream again;
  REQUIRE(run_calibrate_command(o, again) == 0);
  const nlohmann::json j2 = nlohmann::json::parse(test::slurp(dir / "out" / "calibration.json"));
  CHECK(j2["simulations"]["completed_before"] == 6);
  CHECK(j2["parameters"][0]["value"].get<double>() == Approx(k).epsilon(1e-9));
}

TEST_CASE("calibrate refuses bad input before running anything", "[calibrate]") {
  const fs::path dir = test::scratch("calibrate_bad");
  fs::create_directories(dir / "ds");
  std::ofstream(dir / "ds" / "dataset.yaml")
      << "source: a test\ncase: " << kCase << "\nobservables:\n  - {metric: compression_E_Pa, value: 1, uncertainty: 1, unit: Pa}\n";
  CalibrateOptions o;
  o.datasets = {(dir / "ds").string()};
  o.out_dir = (dir / "out").string();
  o.plots = false;
  o.exe = "/bin/false";
  std::ostringstream log;
  o.params = {"pairs.*.kn_Nm=[1000,2000]"};  // not a key of the case
  CHECK(run_calibrate_command(o, log) == 2);
  o.params = {"pairs.*.kn_N_m=[1000,2000]", "pairs.*.kn_N_m=[1,2]"};
  CHECK(run_calibrate_command(o, log) == 2);
  o.params = {"pairs.*.kn_N_m=[1000,2000]"};
  o.budget = 2;  // fewer first-batch points than a surrogate in one parameter needs
  CHECK(run_calibrate_command(o, log) == 2);
  CHECK_FALSE(fs::exists(dir / "out" / "runs"));

  // No --budget: --points-per-param times the parameter count, so 2 per parameter is 2 points for one
  // parameter and 4 for two; a third of each (rounded, at least 1) is the second batch, which leaves 1 and
  // 3 first-batch points, each one fewer than d + 2 (3, 4): both refused, the message giving the budget
  // that follows from the count (a budget that ignored the count would say 2 both times)
  std::ostringstream err;
  std::streambuf* old = std::cerr.rdbuf(err.rdbuf());
  o.budget = 0;
  o.points_per_param = 2;
  const int one = run_calibrate_command(o, log);
  o.params = {"pairs.*.kn_N_m=[1000,2000]", "pairs.0.friction=[0.2,0.8]"};
  const int two = run_calibrate_command(o, log);
  std::cerr.rdbuf(old);
  CHECK(one == 2);
  CHECK(two == 2);
  CHECK_THAT(err.str(), Catch::Contains("--points-per-param 2 (budget 2): the first batch (1 points) needs at least 3 points for 1 parameter"));
  CHECK_THAT(err.str(), Catch::Contains("--points-per-param 2 (budget 4): the first batch (3 points) needs at least 4 points for 2 parameters"));
  CHECK_FALSE(fs::exists(dir / "out" / "runs"));
}
