// The small press fill (cases/press/small_fill.yaml) as a regression test on its areal-density map: a
// run with another seed than the stored reference map passes `tiledem compare`'s tolerance, a run with
// the shoe 20 % faster fails it (docs/press.md: the noise floor and the figures).
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "case_file.h"
#include "compare.h"
#include "runner.h"
#include "test_run.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(TILEDEM_SOURCE_DIR) + "/cases/press/small_fill.yaml";
const std::string kReference = std::string(TILEDEM_SOURCE_DIR) + "/tests/data/press/small_fill_map.csv";

// The tolerances, from the noise floor measured on the case as committed (0.35 m/s, 0.01 s dwell; maps
// of 30 x 20 cells of 1 mm, smoothing 2 mm; docs/press.md has the commands; remeasured 2026-12-25 with
// the neighbour skin 0.5 mm instead of 0.3, which changes the trajectories, not the fill):
//   seeds 11, 12, 13: mean areal density 6.2006, 6.1608, 6.1448 kg/m^2 (std 0.47 %, largest pair 0.90 %);
//   rel_l2 between them 0.030-0.036;
//   shoe 20 % faster (0.42 m/s), seeds 11, 12, 13: 5.7965, 5.8329, 5.6414 kg/m^2, -5.1 % to -9.0 % from
//   each seed of the reference speed; rel_l2 0.069-0.107.
//   (At the 0.3 mm skin, 2026-12-22: seeds 6.1713, 6.1588, 6.0752, largest pair 1.58 %, rel_l2 0.031-0.035;
//   faster -5.0 % to -7.9 %, rel_l2 0.066-0.100.)
// A tolerance of 2 % on the mean lies above the largest seed-to-seed difference (0.90 %; 1.58 % before)
// and below the smallest speed effect (5.1 %); 0.05 on rel_l2 sits between 0.036 and 0.069.
constexpr double kSmoothing_m = 0.002;
constexpr double kMeanTolerance = 0.02;
constexpr double kL2Tolerance = 0.05;
const std::vector<std::string> kFaster = {"walls.1.motion.times_s=[0, 0.083333, 0.093333, 0.176667]",
                                          "stages.2.duration_s=0.176667"};

// Run the case with `sets` (--set overrides) into test_out/<name>; its folder.
std::string run_fill(const std::string& name, std::vector<std::string> sets) {
  const fs::path out = fs::path(TILEDEM_BINARY_DIR) / "test_out" / name;
  fs::remove_all(out);
  std::ostringstream log;
  omp_set_num_threads(1);
  Runner r(load_case(kCase, sets), test::quiet_run_options(out, log));
  const RunResult res = r.run();
  INFO(log.str());
  REQUIRE(res.status == RunStatus::completed);
  return out.string();
}

int compare_command(const std::string& run) {
  CompareOptions o;
  o.a = run, o.b = kReference, o.smoothing_m = kSmoothing_m;
  o.tolerances = {"mean_rel_diff=" + std::to_string(kMeanTolerance), "rel_l2=" + std::to_string(kL2Tolerance)};
  std::ostringstream out, err;
  const int rc = run_compare_command(o, out, err);
  INFO(out.str() << err.str());
  return rc;
}

}  // namespace

TEST_CASE("small press fill: another seed passes the reference map, a 20 % faster shoe fails it", "[press][slow]") {
  // The reference: `tiledem run cases/press/small_fill.yaml` (seed 11), its density_map.csv. Two runs of
  // about 35 s of CPU each.
  const ArealMap ref = read_areal_map(kReference);
  const std::string seed_run = run_fill("press_fill_seed", {"sources.0.seed=12"});
  const CompareResult s = compare_maps(read_areal_map(seed_run), ref, kSmoothing_m);
  CHECK(std::abs(s.mean_rel_diff) <= kMeanTolerance);
  CHECK(s.rel_l2 <= kL2Tolerance);
  CHECK(compare_command(seed_run) == 0);
  const std::string fast_run = run_fill("press_fill_fast", [] {
    auto v = kFaster;
    v.push_back("sources.0.seed=12");
    return v;
  }());
  const CompareResult f = compare_maps(read_areal_map(fast_run), ref, kSmoothing_m);
  CHECK(f.mean_rel_diff < -kMeanTolerance);  // a faster shoe leaves less powder in the cavity
  CHECK(f.rel_l2 > kL2Tolerance);
  CHECK(compare_command(fast_run) == 1);
}
