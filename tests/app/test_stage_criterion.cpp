// When a stage's stop criterion is judged. A settle stage that switches the stiffness starts from a
// state at rest under the previous stiffness: its kinetic energy is below the criterion before the new
// stiffness has acted. The criterion is therefore judged only after the stage has run (at its first
// check, 100 steps in) and not before `min_duration_s`. This was the cause of the compression case's
// stiff end reading E 22 % above the landed sweep (docs/compression.md): its `relax` stage ended after
// 0 steps, and the press started on a bed with the overlaps of the 250 N/m pour at 10 000 N/m.
//
// Physics checked: one granule resting on a plane under gravity is at rest where the spring carries its
// weight, overlap delta = m g / k (linear law; the dashpot carries nothing at rest).
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>
#include <string>

#include "case_file.h"
#include "engine.h"
#include "runner.h"
#include "test_files.h"
#include "test_run.h"

using namespace tiledem;

namespace {

constexpr double kRho = 1650, kR = 0.0005, kG = 9.81;
const double kMass = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;  // 8.64e-7 kg

// One 1 mm granule released just above a floor; `drop` settles it at k1 = 400 N/m, `relax` at the
// pairs' own 1600 N/m (4 k1).
std::string one_granule(const std::string& relax_extra) {
  return R"(materials:
  - {name: granule, density_kg_m3: 1650}
  - {name: steel}
pairs:
  - {materials: [granule, granule], kn_N_m: 1600, restitution: 0.5, friction: 0.3}
  - {materials: [granule, steel], kn_N_m: 1600, restitution: 0.5, friction: 0.3}
sieve: {sizes_m: [0.0009, 0.0011], passing_percent: [0, 100]}
sources:
  - name: one
    material: granule
    kind: list
    granules: [{position_m: [0, 0, 0.00052], diameter_m: 0.001}]
walls:
  - {name: floor, kind: plane, material: steel, point_m: [0, 0, 0], normal: [0, 0, 1]}
stages:
  - {name: fill, kind: fill, sources: [one], duration_s: 0.0001}
  - {name: drop, kind: settle, kn_N_m: 400, ke_per_granule_J: 1.0e-20, max_duration_s: 2}
  - {name: relax, kind: settle, ke_per_granule_J: 1.0e-20, max_duration_s: 2)" +
         relax_extra + R"(}
domain: {lo_m: [-0.5, -0.5, -0.01], hi_m: [0.5, 0.5, 1.0]}
seed: 1
)";
}

struct Result {
  double overlap_m = 0;  // of the granule with the floor at the end, m
  std::int64_t relax_steps = 0;
  double relax_s = 0, dt_s = 0;
};

Result run(const std::string& relax_extra, const std::string& name) {
  test::OneThread one;
  std::ostringstream log;
  Runner r(load_case_from_string(one_granule(relax_extra), "one_granule.yaml", TILEDEM_SOURCE_DIR),
           test::quiet_run_options(test::scratch("stage_criterion_" + name), log));
  const RunResult res = r.run();
  INFO(log.str());
  REQUIRE(res.status == RunStatus::completed);
  const Particles& p = r.engine().particles();
  REQUIRE(p.size() == 1);
  Result out;
  out.overlap_m = kR - p.x[0].z;
  REQUIRE(res.summary.stages.size() == 3);
  out.relax_steps = res.summary.stages[2].steps;
  out.relax_s = res.summary.stages[2].end_s - res.summary.stages[2].start_s;
  out.dt_s = r.engine().dt();
  return out;
}

}  // namespace

TEST_CASE("a settle stage that stiffens the contacts is not over before the new stiffness acts", "[runner][stage_criterion]") {
  const Result r = run("", "switch");
  INFO("relax: " << r.relax_steps << " steps, overlap " << r.overlap_m << " m");
  // At rest delta = m g / k = 5.3e-9 m at 1600 N/m. The residual motion at the criterion (KE < 1e-20 J)
  // is an oscillation of amplitude at most sqrt(2 KE / k) = 3.5e-12 m, 7e-4 of it: 0.1 % holds that and
  // fails the 2.1e-8 m that the 400 N/m overlap would leave (the stage over at once).
  CHECK(r.relax_steps >= 100);
  CHECK(r.overlap_m == Approx(kMass * kG / 1600).epsilon(1e-3));
}

TEST_CASE("min_duration_s delays the stop criterion, and is refused where it means nothing", "[runner][stage_criterion]") {
  const Result r = run(", min_duration_s: 0.05", "min");
  INFO("relax: " << r.relax_steps << " steps of " << r.dt_s << " s, " << r.relax_s << " s");
  // The stage lasts at least 0.05 s, whatever the criterion says before, and the granule ends at rest.
  CHECK(r.relax_s >= 0.05 - 0.5 * r.dt_s);
  CHECK(r.overlap_m == Approx(kMass * kG / 1600).epsilon(1e-3));

  // Refused: without max_duration_s, and longer than it, each naming the key
  auto refused = [](const std::string& stage, const std::string& what) {
    std::string y = one_granule("");
    const std::string line = "  - {name: relax, kind: settle, ke_per_granule_J: 1.0e-20, max_duration_s: 2}";
    const auto at = y.find(line);
    REQUIRE(at != std::string::npos);
    y.replace(at, line.size(), stage);
    try {
      load_case_from_string(y, "one_granule.yaml", TILEDEM_SOURCE_DIR);
      FAIL("accepted: " << stage);
    } catch (const CaseError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find("stages[2].min_duration_s") != std::string::npos);
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  refused("  - {name: relax, kind: settle, duration_s: 0.1, min_duration_s: 0.05}", "needs `max_duration_s`");
  refused("  - {name: relax, kind: settle, ke_per_granule_J: 1.0e-20, max_duration_s: 0.1, min_duration_s: 0.2}",
          "longer than `max_duration_s`");
}
