// The `air` keys of a case (drag by the interstitial gas, src/engine/fluid.h): read with their
// defaults, bad values refused naming the key, properties without a drag law refused, the scale
// transform's parcel rule (a coarse-grained run's parcel falls at the real granule's terminal
// velocity), and the time step refused against the drag response time.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>
#include <string>

#include "case_file.h"
#include "runner.h"
#include "schema.h"
#include "test_files.h"
#include "test_run.h"

using namespace tiledem;

namespace {

// One granule of the sieve's single size (d_m, real) and 1100 kg/m^3 falling from rest for 2.5 s in
// a tall empty domain (a 1.2 mm granule falls 12 m); `extra` at the root (the air, the scale).
std::string falling_case(const std::string& d_m, const std::string& extra) {
  return "materials:\n"
         "  - {name: granule, density_kg_m3: 1100}\n"
         "pairs:\n"
         "  - {materials: [granule, granule], kn_N_m: 1, restitution: 0.5}\n"
         "sieve: {sizes_m: [" + d_m + "], passing_percent: [100]}\n"
         "sources:\n"
         "  - {name: one, material: granule, lo_m: [-0.01, -0.01, -0.01], hi_m: [0.01, 0.01, 0.01], count: 1}\n"
         "stages:\n"
         "  - {name: fall, kind: fill, sources: [one], duration_s: 2.5}\n"
         "time_step: {dt_s: 5.0e-5}\n"
         "neighbour: {skin_m: 1.0}\n"
         "domain: {lo_m: [-1, -1, -15], hi_m: [1, 1, 1]}\n" + extra;
}

CaseConfig load(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  return load_case_from_string(yaml, "air.yaml", "/b", sets);
}

// The problems of a refused case, one per line.
std::string refusal(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    load(yaml, sets);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

// Run `cfg` quietly on one thread; the velocity of its one granule at the end, m/s.
Vec3 final_velocity(const CaseConfig& cfg, const std::string& name) {
  test::OneThread one;
  std::ostringstream log;
  Runner r(cfg, test::quiet_run_options(test::scratch("air/" + name), log));
  REQUIRE(r.run().status == RunStatus::completed);
  REQUIRE(r.engine().particles().size() == 1);
  return r.engine().particles().v[0];
}

// The Schiller-Naumann terminal velocity of a sphere in air at 20 C (as in tests/engine/test_air_drag.cpp).
double terminal(double d, double rho_p) {
  const double mu = 1.81e-5, rho_f = 1.2, weight = rho_p * M_PI / 6 * d * d * d * 9.81 * (1 - rho_f / rho_p);
  double lo = 0, hi = 100;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi), re = rho_f * v * d / mu;
    (3 * M_PI * mu * d * v * (1 + 0.15 * std::pow(re, 0.687)) > weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST_CASE("the air keys are read with their units and defaults", "[air_drag][case]") {
  const CaseConfig none = load(falling_case("0.0003", ""));
  CHECK(none.air.drag == DragLaw::none);
  const CaseConfig a = load(falling_case("0.0003", "air: {drag: schiller_naumann}\n"));
  CHECK(a.air.drag == DragLaw::schiller_naumann);
  CHECK(a.air.viscosity_pa_s == 1.81e-5);
  CHECK(a.air.density_kg_m3 == 1.2);
  CHECK(a.air.drag_correction == 1.0);
  CHECK(a.air.velocity_m_s == Vec3{0, 0, 0});
  CHECK(a.air.coarse_grain == 1.0);
  const CaseConfig b = load(falling_case("0.0003", "air: {drag: stokes, viscosity_Pa_s: 1.0e-3, density_kg_m3: 998, "
                                                   "velocity_m_s: [0.1, 0, -0.2], drag_correction: 1.5}\n"));
  CHECK(b.air.drag == DragLaw::stokes);
  CHECK(b.air.viscosity_pa_s == 1e-3);
  CHECK(b.air.density_kg_m3 == 998);
  CHECK(b.air.velocity_m_s == Vec3{0.1, 0, -0.2});
  CHECK(b.air.drag_correction == 1.5);
  // --set reaches them (the loop's candidates set them so)
  const CaseConfig c = load(falling_case("0.0003", ""), {"air.drag=schiller_naumann", "air.drag_correction=2"});
  CHECK(c.air.drag == DragLaw::schiller_naumann);
  CHECK(c.air.drag_correction == 2);
  // The reference names the unit of the viscosity
  CHECK(unit_of_key("viscosity_Pa_s") == "Pa s");
}

TEST_CASE("bad air values are refused naming the key", "[air_drag][case]") {
  const std::string e1 = refusal(falling_case("0.0003", "air: {drag: schiller_naumann, viscosity_Pa_s: -1.8e-5}\n"));
  CHECK(e1.find("air.viscosity_Pa_s") != std::string::npos);
  const std::string e2 = refusal(falling_case("0.0003", "air: {drag: sutherland}\n"));
  CHECK(e2.find("air.drag") != std::string::npos);
  CHECK(e2.find("schiller_naumann") != std::string::npos);
  const std::string e3 = refusal(falling_case("0.0003", "air: {drag: stokes, drag_correction: 0}\n"));
  CHECK(e3.find("air.drag_correction") != std::string::npos);
  const std::string e4 = refusal(falling_case("0.0003", "air: {drag: stokes, density_kg_m3: -1}\n"));
  CHECK(e4.find("air.density_kg_m3") != std::string::npos);
  // Properties of a gas that is not there: refused, the message says how to switch it on
  const std::string e5 = refusal(falling_case("0.0003", "air: {viscosity_Pa_s: 1.8e-5}\n"));
  CHECK(e5.find("air.viscosity_Pa_s") != std::string::npos);
  CHECK(e5.find("air.drag: schiller_naumann") != std::string::npos);
  const std::string e6 = refusal(falling_case("0.0003", ""), {"air.drag_correction=2"});
  CHECK(e6.find("air.drag_correction") != std::string::npos);
}

TEST_CASE("a coarse-grained run's parcel falls at the real granule's terminal velocity", "[air_drag][scale]") {
  // A real 300 um granule, 1100 kg/m^3: 1.257 m/s (Re 25); at coarse_grain 4 the one simulated granule
  // (the count 1 rounds up to 1) is 1.2 mm and stands for 64 real ones: the same speed, where a real
  // 1.2 mm granule falls at 4.80 m/s. After 2.5 s (27 response times tau_p / (f + Re f') = 0.092 s)
  // the transient is 2e-12: tolerance 1e-8 (round-off of 5e4 steps)
  const double vt = terminal(300e-6, 1100);
  const CaseConfig real = load(falling_case("0.0003", "air: {drag: schiller_naumann}\n"));
  const CaseConfig parcel = load(falling_case("0.0003", "air: {drag: schiller_naumann}\nscale: {coarse_grain: 4}\n"));
  CHECK(parcel.air.coarse_grain == 4);
  CHECK(parcel.sieve.size_m[0] == Approx(1.2e-3));
  CHECK(-final_velocity(real, "real").z == Approx(vt).epsilon(1e-8));
  CHECK(-final_velocity(parcel, "parcel").z == Approx(vt).epsilon(1e-8));
  CHECK(terminal(1.2e-3, 1100) == Approx(4.80).epsilon(1e-2));
}

TEST_CASE("a time step above the drag response time is refused, naming air", "[air_drag][dt]") {
  // tau_p / C = rho_p d^2 / (18 mu C) = 1100 (3e-4)^2 / (18 x 10 x 100) = 5.5e-9 s against dt = 5e-5 s
  const CaseConfig cfg =
      load(falling_case("0.0003", "air: {drag: stokes, viscosity_Pa_s: 10, drag_correction: 100}\n"));
  std::ostringstream log;
  try {
    Runner r(cfg, test::quiet_run_options(test::scratch("air/dt"), log));
    FAIL("not refused");
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    CHECK(m.find("air") != std::string::npos);
    CHECK(m.find("5.5e-09") != std::string::npos);
  }
}
