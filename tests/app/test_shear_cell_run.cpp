// The short ring shear cell (tests/inputs/shear_cell_short.yaml: x16, one pre-shear at 4 kPa) run
// through the production path: a completed run gives a steady-state angle within physical bounds, and a
// cell not filled enough or a lid that never reaches the bed fails the run with a message instead of
// giving a number. In the cell with rough vanes (tests/inputs/shear_cell_short_rough.yaml), without
// rolling resistance, the angle grows with mu_gg (with the case's mu_r 0.19 the growth is smaller than
// one pre-shear's scatter between specimens); in the plain cell at x16 the 4 mm vanes are smaller than
// the granules and the measured tau / sigma follows the walls, not mu_gg (docs/calibration.md).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "case_file.h"
#include "runner.h"
#include "test_run.h"

using namespace tiledem;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(TILEDEM_SOURCE_DIR) + "/tests/inputs/shear_cell_short.yaml";
const std::string kRough = std::string(TILEDEM_SOURCE_DIR) + "/tests/inputs/shear_cell_short_rough.yaml";

RunResult run_short(const std::vector<std::string>& sets, const std::string& tag, fs::path* out_dir = nullptr,
                    const std::string& file = kCase) {
  // (out_dir: where the run wrote, for tests that read its files)
  const fs::path out = fs::temp_directory_path() / ("tiledem_shear_cell_" + tag);
  std::ostringstream log;
  RunResult res = test::run_case_quiet(file, sets, out, log);
  if (res.status != RunStatus::completed) UNSCOPED_INFO(tag << ": " << res.message);
  if (out_dir) *out_dir = out;
  return res;
}

}  // namespace

TEST_CASE("short shear cell: a cell not filled enough and a lid that never reaches the bed fail with a message",
          "[shear_cell][run]") {
  // A sixth of the mass: the levelled bed is a few mm high, below min_bed_height_m (12 mm)
  const RunResult under = run_short({"sources.0.mass_kg=0.025"}, "underfilled");
  CHECK(under.status == RunStatus::failed);
  CHECK_THAT(under.message, Catch::Contains("not filled enough") && Catch::Contains("min_bed_height_m"));
  CHECK(under.summary.metrics.count("phi_sf_deg") == 0);
  // The lid left where it waited during the pour (no start_touching): 20 mm above the bed, it never
  // carries its target
  const RunResult lost = run_short({"sources.0.mass_kg=0.15", "stages.3.start_touching=false"}, "lost_contact");
  CHECK(lost.status == RunStatus::failed);
  CHECK_THAT(lost.message, Catch::Contains("has no contact with the bed") && Catch::Contains("'lid'"));
  CHECK(lost.summary.metrics.count("phi_sf_deg") == 0);
}

TEST_CASE("short shear cell: the torque-derived tau / sigma and the inertial number are within physical bounds",
          "[shear_cell][run]") {
  const RunResult r = run_short({}, "default");
  REQUIRE(r.status == RunStatus::completed);
  const auto& m = r.summary.metrics;
  REQUIRE(m.count("phi_sf_deg"));
  const double mu = std::tan(m.at("phi_sf_deg") * M_PI / 180);
  INFO("tau / sigma at pre-shear " << mu);
  // Above the frictionless spheres' 0.1 (Peyneau & Roux 2008, Phys. Rev. E 78, 011307: mu* ~ 0.1 at
  // mu = 0; friction and rolling resistance only add), below 1 (sheared sphere packings with sliding
  // and rolling friction stay below 0.8: Estrada et al. 2011, Phys. Rev. E 84, 011306)
  CHECK(mu > 0.1);
  CHECK(mu < 1.0);
  // The inertial number of the short case (1 rad/s, x16): dense flow, 5e-3 .. 1e-2 as docs/calibration.md
  // estimates (0.04 m x 1 rad/s / ~0.02 m x 5.4 mm x sqrt(1650 / 4000) = 7e-3)
  CHECK(m.at("inertial_number") > 3e-3);
  CHECK(m.at("inertial_number") < 2e-2);
}

TEST_CASE("short shear cell with rough vanes: without rolling resistance the steady-flow angle grows with mu_gg",
          "[shear_cell][run]") {
  // The bed shears between the rough vane tips (mu 1 on lid and floor vanes), so tau / sigma is the
  // bed's own. Sheared assemblies of frictional spheres: the macroscopic friction rises with the
  // contact friction and levels off above about 0.5 (da Cruz et al. 2005, Phys. Rev. E 72, 021309;
  // Chialvo, Sun & Sundaresan 2012, Phys. Rev. E 85, 021305). The case's rolling resistance (mu_r 0.19)
  // masks it in this short case: one pre-shear's angle scatters by 2-4 deg between specimens, and over
  // three seeds (2024 = the case's, 2, 3) mu_gg 0 gave 22.5, 23.2, 25.7 deg and 0.9 gave 24.2-33.5, a
  // rise of 1.5 standard errors (a test on one specimen each passed or failed with the round-off).
  // With mu_r = 0 the contact friction carries the bed alone. Measured (2026-12-22, seeds 2024, 2, 3):
  // mu_gg 0: 18.4, 21.3, 21.1 deg; 0.5: 24.2, 33.7, 33.6 deg; paired rises 5.8, 12.4, 12.5 (mean 10.2,
  // standard error 2.2). Asserted: the mean rise over the three specimens above 3 deg (3.3 standard
  // errors below the measured rise, and a growth that one specimen's 2-4 deg scatter cannot make by
  // itself); both means above the frictionless spheres' tau / sigma 0.1 (Peyneau & Roux 2008, Phys.
  // Rev. E 78, 011307) and below 0.8 (38.7 deg: sheared sphere packings with sliding and rolling
  // friction, Estrada et al. 2011, Phys. Rev. E 84, 011306).
  const char* seeds[] = {"2024", "2", "3"};
  double a = 0, b = 0;
  for (const char* sd : seeds) {
    const std::string seed = std::string("seed=") + sd;
    const RunResult low = run_short({"pairs.0.friction=0", "pairs.0.rolling_friction=0", seed},
                                    std::string("rough_mu_0_s") + sd, nullptr, kRough);
    const RunResult high = run_short({"pairs.0.friction=0.5", "pairs.0.rolling_friction=0", seed},
                                     std::string("rough_mu_05_s") + sd, nullptr, kRough);
    REQUIRE(low.status == RunStatus::completed);
    REQUIRE(high.status == RunStatus::completed);
    const double x = low.summary.metrics.at("phi_sf_deg"), y = high.summary.metrics.at("phi_sf_deg");
    UNSCOPED_INFO("seed " << sd << ": phi_sf " << x << " deg at mu_gg 0, " << y << " deg at mu_gg 0.5");
    a += x / 3;
    b += y / 3;
  }
  INFO("mean phi_sf " << a << " deg at mu_gg 0, " << b << " deg at mu_gg 0.5");
  CHECK(b - a > 3);
  const double deg = 180 / M_PI;
  CHECK(a > std::atan(0.1) * deg);
  CHECK(b < std::atan(0.8) * deg);
}
