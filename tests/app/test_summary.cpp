// summary.json: every field present with its unit in the name, rates derived, non-finite as null,
// written atomically.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "summary.h"

using namespace tiledem;
namespace fs = std::filesystem;

TEST_CASE("summary.json holds the run, its rates and its stages", "[summary]") {
  RunSummary s;
  s.version = "0.1.0";
  s.case_file = "cases/examples/pour_box.yaml";
  s.steps = 20000;
  s.simulated_time_s = 0.2;
  s.wall_time_s = 4.0;
  s.particle_steps = 4.0e7;
  s.granules_inserted = 2100;
  s.granules_removed = 100;
  s.granules_final = 2000;
  s.threads = 2;
  s.time_step_s = 1e-5;
  s.stages.push_back({"pour", "fill", 0.0, 0.1, 10000, 2.5, "duration"});
  s.stages.push_back({"settle", "settle", 0.1, 0.2, 10000, 0.0, "kinetic energy below 1e-12 J"});
  s.metrics["packing_fraction"] = 0.58;
  s.metrics["broken"] = std::nan("");

  const nlohmann::json j = nlohmann::json::parse(summary_json(s));
  CHECK(j["version"] == "0.1.0");
  CHECK(j["case_file"] == "cases/examples/pour_box.yaml");
  CHECK(j["steps"] == 20000);
  CHECK(j["simulated_time_s"] == 0.2);
  CHECK(j["wall_time_s"] == 4.0);
  CHECK(j["particle_steps"] == 4.0e7);
  CHECK(j["particle_steps_per_s"] == 1.0e7);
  CHECK(j["steps_per_s"] == 5000.0);
  CHECK(j["granules_inserted"] == 2100);
  CHECK(j["granules_removed"] == 100);
  CHECK(j["granules_final"] == 2000);
  CHECK(j["threads"] == 2);
  CHECK(j["time_step_s"] == 1e-5);
  REQUIRE(j["stages"].size() == 2);
  CHECK(j["stages"][0]["name"] == "pour");
  CHECK(j["stages"][0]["kind"] == "fill");
  CHECK(j["stages"][0]["end_s"] == 0.1);
  CHECK(j["stages"][0]["steps_per_s"] == 4000.0);
  CHECK(j["stages"][1]["steps_per_s"].is_null());  // no wall time: no rate
  CHECK(j["stages"][1]["end_reason"] == "kinetic energy below 1e-12 J");
  CHECK(j["metrics"]["packing_fraction"] == 0.58);
  CHECK(j["metrics"]["broken"].is_null());
}

TEST_CASE("summary of a run that did not start, and the atomic write", "[summary]") {
  RunSummary s;
  s.case_file = "bad \xff name";  // invalid UTF-8 is replaced, not thrown
  const nlohmann::json j = nlohmann::json::parse(summary_json(s));
  CHECK(j["particle_steps_per_s"].is_null());
  CHECK(j["stages"].is_array());
  CHECK(j["metrics"].is_object());

  fs::path dir = fs::path(TILEDEM_BINARY_DIR) / "test_app_out" / "summary";
  fs::remove_all(dir);
  fs::create_directories(dir);
  s.steps = 5;
  write_summary((dir / "summary.json").string(), s);
  std::ifstream in(dir / "summary.json");
  CHECK(nlohmann::json::parse(in)["steps"] == 5);
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}

TEST_CASE("summary.json leads with the status and the failure message", "[summary]") {
  RunSummary s;
  s.version = "0.1.0";
  CHECK(nlohmann::ordered_json::parse(summary_json(s)).begin().key() == "version");  // no status: none written
  s.status = "failed";
  s.message = "granule 12 at (0.1, 0.2, \xff) m";  // message text from the engine may hold bad UTF-8
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(summary_json(s));
  auto it = j.begin();
  CHECK(it.key() == "status");
  CHECK(*it == "failed");
  ++it;
  CHECK(it.key() == "message");
  CHECK(it->get<std::string>().rfind("granule 12 at", 0) == 0);
}
