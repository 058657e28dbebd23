// The wall friction test (cases/lab/wall_friction.yaml, paper §4.2, Fig. 4 right): the wall yield locus
// analysis (src/app/shear_cell_analysis.h WallYieldLocus) against exact lines with a known angle, and
// the short case (tests/inputs/wall_friction_short.yaml, x16, two normal stresses) through the
// production path: the wall friction angle grows with the granule-wall friction mu_gs, at the Coulomb
// limit on a plate smoother than the bed and capped by the bed on a rougher one, and stays below the
// bed's internal angle (the short ring shear cell with rough vanes, same granules); a ring not filled
// enough and a lid that loses the bed fail the run with a message.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "case_file.h"
#include "plot.h"
#include "runner.h"
#include "shear_cell_analysis.h"
#include "stage.h"
#include "stages/shear.h"
#include "test_run.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(TILEDEM_SOURCE_DIR) + "/tests/inputs/wall_friction_short.yaml";
constexpr double kDeg = 180.0 / 3.14159265358979323846;

RunResult run_case(const std::string& file, const std::vector<std::string>& sets, const std::string& tag) {
  const fs::path out = fs::temp_directory_path() / ("tiledem_wall_friction_" + tag);
  std::ostringstream log;
  RunResult res = test::run_case_quiet(file, sets, out, log);
  if (res.status != RunStatus::completed) UNSCOPED_INFO(tag << ": " << res.message);
  else test::check_outputs_declared(load_case(file, sets), out);  // what a dataset may name
  return res;
}
RunResult run_short(const std::vector<std::string>& sets, const std::string& tag) { return run_case(kCase, sets, tag); }
std::string mu_gs(double mu) { return "pairs.1.friction_angle_deg=" + std::to_string(std::atan(mu) * kDeg); }

}  // namespace

TEST_CASE("wall yield locus: phi_w through the origin, the fitted line and adhesion, per-point angles", "[wall_friction]") {
  // On the line tau = 0.5 sigma: every angle is atan(0.5) = 26.565 deg, no adhesion (exact to rounding)
  const WallYieldLocus a = analyse_wall_yield_locus({{1000, 500}, {2000, 1000}, {3000, 1500}, {4000, 2000}});
  CHECK(a.phi_w_deg == Approx(std::atan(0.5) * kDeg).epsilon(1e-12));
  CHECK(a.phi_w_lin_deg == Approx(std::atan(0.5) * kDeg).epsilon(1e-12));
  CHECK(a.adhesion_pa == Approx(0).margin(1e-9));
  for (double p : a.phi_x_deg) CHECK(p == Approx(std::atan(0.5) * kDeg).epsilon(1e-12));
  // With adhesion, tau = 200 + 0.4 sigma: the fitted line gives both; the line through the origin is
  // the least-squares slope sum(s t) / sum(s^2) = 0.4 + 200 sum(s) / sum(s^2) = 0.4 + 200 x 6000 / 14e6
  const WallYieldLocus b = analyse_wall_yield_locus({{1000, 600}, {2000, 1000}, {3000, 1400}});
  CHECK(b.adhesion_pa == Approx(200).epsilon(1e-9));
  CHECK(b.phi_w_lin_deg == Approx(std::atan(0.4) * kDeg).epsilon(1e-12));
  CHECK(b.phi_w_deg == Approx(std::atan(0.4 + 200.0 * 6000 / 14e6) * kDeg).epsilon(1e-12));
  CHECK(b.phi_x_deg[0] == Approx(std::atan(0.6) * kDeg).epsilon(1e-12));
  CHECK_THROWS_WITH(analyse_wall_yield_locus({{1000, 500}}), Catch::Contains("at least 2"));
  CHECK_THROWS_WITH(analyse_wall_yield_locus({{1000, 500}, {0, 10}}), Catch::Contains("no positive normal stress"));
  CHECK_THROWS_WITH(analyse_wall_yield_locus({{1000, 500}, {1000, 600}}), Catch::Contains("same normal stress"));
}

TEST_CASE("wall yield locus plot: points, the line through the origin and the fitted line", "[wall_friction][plot]") {
  if (!gnuplot_available()) return;  // the plot tests of test_plot.cpp say so
  const WallYieldLocus w = analyse_wall_yield_locus({{1000, 520}, {2000, 980}, {3000, 1510}, {4000, 1990}});
  const std::string dir = (fs::temp_directory_path() / "tiledem_wall_plot").string();
  fs::create_directories(dir);
  plot_wall_yield_locus(w, "test", dir + "/wall.csv", dir + "/wall.png");
  CHECK(fs::file_size(dir + "/wall.png") > 1000);
}
TEST_CASE("the wall friction case: steady slides at 4 or more normal stresses, each measured on the plate",
          "[wall_friction][case]") {
  const CaseConfig c = load_case(std::string(TILEDEM_SOURCE_DIR) + "/cases/lab/wall_friction.yaml");
  std::set<double> targets;
  for (const StageConfig& s : c.stages) {
    if (s.kind != "shear") continue;
    const ShearParams& p = stage_params<ShearParams>(s);
    CHECK(p.measure == "plate");
    CHECK(p.until == ShearParams::Until::steady);
    REQUIRE(s.servo_target_pa);
    targets.insert(*s.servo_target_pa);
  }
  CHECK(targets.size() >= 4);  // the issue: a wall yield locus at 4 normal stresses at least
}

TEST_CASE("short wall friction: phi_w grows with mu_gs, at the Coulomb limit on a plate smoother than the bed",
          "[wall_friction][run]") {
  // mu_gs = 0.2 (11.31 deg), below mu_gg = 0.5: the rough lid holds the bed, so every granule-plate
  // contact slides along the plate's turn and carries mu_gs times its normal force: tau_w / sigma_w =
  // mu_gs times the contacts' load-weighted mean radius over the uniform-stress radius
  // 2 (ro^3 - ri^3) / (3 (ro^2 - ri^2)) = 40.8 mm. Contact centres lie within ri + r_min .. ro - r_min
  // (31.6..48.4 mm at x16), so that ratio is 1 to within a few percent (3 %). One specimen's ratio
  // scatters by more than that: measured over 8 runs (seeds 2024, 2, 3 and this test's rounded angle,
  // on two binaries with round-off-different trajectories) 0.952-1.054, mean 0.987, sd 0.040, so the
  // measurement is the mean of three specimens (seeds 2024 = the case's, 2, 3; sd of the mean 0.023),
  // and the tolerance is the 3 % and three times that sd in quadrature, 0.076, rounded up to 0.08.
  const double mu_low = 0.2, mu_case = std::tan(26 / kDeg);
  double tan_low = 0, phi_low = 0;
  for (const char* seed : {"2024", "2", "3"}) {
    const RunResult low = run_short({mu_gs(mu_low), std::string("seed=") + seed}, std::string("low_s") + seed);
    REQUIRE(low.status == RunStatus::completed);
    REQUIRE(low.summary.metrics.count("phi_w_deg"));
    CHECK(low.summary.metrics.count("wall_point2_phi_x_deg"));  // two points, each with its own angle
    INFO("seed " << seed << ": phi_w " << low.summary.metrics.at("phi_w_deg") << " deg at mu_gs 0.2");
    phi_low += low.summary.metrics.at("phi_w_deg") / 3;
    tan_low += std::tan(low.summary.metrics.at("phi_w_deg") / kDeg) / 3;
  }
  const RunResult mid = run_short({}, "case");
  REQUIRE(mid.status == RunStatus::completed);
  const auto& mm = mid.summary.metrics;
  REQUIRE(mm.count("phi_w_deg"));
  INFO("phi_w " << phi_low << " deg at mu_gs 0.2 (mean of 3), " << mm.at("phi_w_deg") << " deg at mu_gs 0.488");
  const double r_low = tan_low / mu_low;
  CHECK(r_low > 0.92);
  CHECK(r_low < 1.08);
  // At the case's 0.488 (26 deg, near mu_gg) not every plate contact slides (granules roll on the plate
  // against their rolling resistance, or the layer over it shears): at most the Coulomb limit, and well
  // above the smoother plate's angle (by more than 5 deg over 11.3)
  CHECK(std::tan(mm.at("phi_w_deg") / kDeg) < 1.05 * mu_case);
  CHECK(mm.at("phi_w_deg") > phi_low + 5);
}

TEST_CASE("short wall friction: on a plate rougher than the bed phi_w stays below the bed's internal angle",
          "[wall_friction][run]") {
  // mu_gs = 1.0 (45 deg) against mu_gg = 0.5: the plate can hold more than the bed, so the bed yields at
  // (or next to) the plate, not the plate contacts; tau_w / sigma_w stays far below mu_gs and below the
  // bed's internal angle, measured on the same granules in the short ring shear cell with rough vanes
  // (tests/inputs/shear_cell_short_rough.yaml, phi_sf of steady flow at 4 kPa): a wall yield locus
  // above the bed's own cannot be measured, the bed would shear inside instead. Measured 23.4 against
  // 31.3 deg; the window means scatter by about 1 deg at x16, so the strict comparison has a margin
  const RunResult rough = run_short({mu_gs(1.0)}, "rough_plate");
  const RunResult cell =
      run_case(std::string(TILEDEM_SOURCE_DIR) + "/tests/inputs/shear_cell_short_rough.yaml", {}, "internal");
  REQUIRE(rough.status == RunStatus::completed);
  REQUIRE(cell.status == RunStatus::completed);
  REQUIRE(rough.summary.metrics.count("phi_w_deg"));
  REQUIRE(cell.summary.metrics.count("phi_sf_deg"));
  const double phi_w = rough.summary.metrics.at("phi_w_deg"), phi_i = cell.summary.metrics.at("phi_sf_deg");
  INFO("phi_w " << phi_w << " deg at mu_gs 1.0; internal angle phi_sf " << phi_i << " deg");
  CHECK(phi_w < phi_i);
  CHECK(std::tan(phi_w / kDeg) < 0.8);  // far below mu_gs = 1.0: the plate contacts do not all slide
}

TEST_CASE("short wall friction: a ring not filled enough and a lid that loses the bed fail the run with a message",
          "[wall_friction][run]") {
  // A fifth of the mass: the levelled bed is a few mm high, below min_bed_height_m (12 mm): the lid's
  // vanes would stand on the plate
  const RunResult under = run_short({"sources.0.mass_kg=0.03"}, "underfilled");
  CHECK(under.status == RunStatus::failed);
  CHECK_THAT(under.message, Catch::Contains("not filled enough") && Catch::Contains("'slide_4kPa'"));
  CHECK(under.summary.metrics.count("phi_w_deg") == 0);

  // After 0.06 s of the first slide the plate and the ring drop at 0.2 m/s, four times faster than the
  // lid's servo may travel (max_speed_m_s 0.05): the bed falls away from the lid
  const RunResult r = run_short({"walls.0.motion={kind: expression, z_m: '-0.2*max(0, t - 0.06)'}",
                                 "walls.1.motion={kind: expression, angle_rad: '1*t', z_m: '-0.2*max(0, t - 0.06)'}",
                                 "stages.4.walls=[ring, plate, lid]"},
                                "lost_contact");
  CHECK(r.status == RunStatus::failed);
  CHECK_THAT(r.message, Catch::Contains("lost contact with the bed") && Catch::Contains("'slide_4kPa'") &&
                            Catch::Contains("below half its target"));
  CHECK(r.summary.metrics.count("phi_w_deg") == 0);
}
