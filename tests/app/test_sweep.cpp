// tiledem sweep's pieces: value lists split at the commas outside brackets, the cartesian product,
// run folder names (readable, stable, unique), summary.json and log reading, and sweep.csv.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "schema.h"
#include "sweep.h"
#include "test_files.h"

using namespace tiledem;

TEST_CASE("sweep value lists split at top-level commas only", "[sweep]") {
  CHECK(split_values("250,400, 800") == std::vector<std::string>{"250", "400", "800"});
  CHECK(split_values("[0,0,1],[0, 1, 1]") == std::vector<std::string>{"[0,0,1]", "[0, 1, 1]"});
  CHECK(split_values("{coarse_grain: 2},x") == std::vector<std::string>{"{coarse_grain: 2}", "x"});
  CHECK(split_values("\"a,b\",'c,d'") == std::vector<std::string>{"\"a,b\"", "'c,d'"});
  CHECK(split_values("[[1,2],[3,4]],5") == std::vector<std::string>{"[[1,2],[3,4]]", "5"});
  CHECK(split_values("7") == std::vector<std::string>{"7"});
  CHECK_THROWS_WITH(split_values("[0,0,1"), Catch::Contains("unclosed `[`"));
  CHECK_THROWS_WITH(split_values("0,0]"), Catch::Contains("unbalanced `]`"));
  CHECK_THROWS_WITH(split_values("\"a,b"), Catch::Contains("unclosed quote"));

  SweepAxis a = parse_sweep_axis("pairs.0.kn_N_m=250,400");
  CHECK(a.key == "pairs.0.kn_N_m");
  CHECK(a.values == std::vector<std::string>{"250", "400"});
  CHECK_THROWS_WITH(parse_sweep_axis("seed"), Catch::Contains("--set seed: expected key.path=value1,value2"));
  CHECK_THROWS_WITH(parse_sweep_axis("~seed"), Catch::Contains("--set ~seed: a removal (`~key.path`) is not a sweep axis"));
  CHECK_THROWS_WITH(parse_sweep_axis("seed=1,,2"), Catch::Contains("--set seed=1,,2: value 2 of 3 is empty"));
  CHECK_THROWS_WITH(parse_sweep_axis("walls.0.normal=[0,0,1"), Catch::Contains("--set walls.0.normal=[0,0,1: the value list: unclosed"));
}

TEST_CASE("the sweep is the cartesian product of the lists, the first axis slowest", "[sweep]") {
  std::vector<SweepAxis> axes = {parse_sweep_axis("a=1,2"), parse_sweep_axis("b=x,y,z"), parse_sweep_axis("c=9")};
  auto runs = sweep_product(axes);
  REQUIRE(runs.size() == 6);  // 2 x 3 x 1
  CHECK(runs[0] == std::vector<std::string>{"a=1", "b=x", "c=9"});
  CHECK(runs[1] == std::vector<std::string>{"a=1", "b=y", "c=9"});
  CHECK(runs[3] == std::vector<std::string>{"a=2", "b=x", "c=9"});
  CHECK(runs[5] == std::vector<std::string>{"a=2", "b=z", "c=9"});
  CHECK(sweep_product({}) == std::vector<std::vector<std::string>>{{}});
}

TEST_CASE("run folder names are readable, stable and unique", "[sweep]") {
  std::vector<SweepAxis> axes = {parse_sweep_axis("pairs.0.kn_N_m=400,800"), parse_sweep_axis("seed=3"),
                                 parse_sweep_axis("walls.0.normal=[0, 0, 1],[0,1,1]")};
  auto runs = sweep_product(axes);
  auto names = run_folder_names(axes, runs);
  REQUIRE(names.size() == 4);
  // A single-valued axis is left out of the name; blanks and brackets become `_`
  CHECK(names[0] == "pairs.0.kn_N_m=400,walls.0.normal=_0,_0,_1_");
  CHECK(names[3] == "pairs.0.kn_N_m=800,walls.0.normal=_0,1,1_");
  CHECK(run_folder_names(axes, runs) == names);  // stable
  // Only fixed values: one run, `run`
  std::vector<SweepAxis> one = {parse_sweep_axis("seed=3")};
  CHECK(run_folder_names(one, sweep_product(one)) == std::vector<std::string>{"run"});
  // Two values that sanitise alike get their hash; a long name is cut with its hash
  std::vector<SweepAxis> alike = {parse_sweep_axis("description=a b,a/b")};
  auto an = run_folder_names(alike, sweep_product(alike));
  CHECK(an[0] != an[1]);
  CHECK_THAT(an[0], Catch::StartsWith("description=a_b~"));
  std::vector<SweepAxis> longer = {parse_sweep_axis("description=" + std::string(200, 'x') + ",y")};
  auto ln = run_folder_names(longer, sweep_product(longer));
  CHECK(ln[0].size() == 96);
  CHECK(ln[0][87] == '~');
  CHECK(ln[1] == "description=y");
}

TEST_CASE("sweep.csv: one row per run, the union of the metrics, quoted fields", "[sweep]") {
  const auto dir = test::scratch("sweep_csv");
  std::ofstream(dir / "summary.json") << R"({"status": "completed", "metrics": {"E_Pa": 4.5e7, "z": 5.5, "gone": null}})";
  SweepRun a;
  REQUIRE(read_run_summary(dir.string(), a));
  CHECK(a.status == "completed");
  CHECK(a.metrics.at("E_Pa") == 4.5e7);
  CHECK(std::isnan(a.metrics.at("gone")));
  SweepRun none;
  CHECK_FALSE(read_run_summary((dir / "nothing").string(), none));

  std::ofstream(dir / "run.log") << "loading\nstep 10 | 50 %\ntiledem: error: the run blew up at t = 0.1 s\n"
                                    "tiledem: the run failed at t = 0.1 s\n";
  CHECK(error_from_log(dir.string()) == "the run blew up at t = 0.1 s");

  std::vector<SweepAxis> axes = {parse_sweep_axis("pairs.0.kn_N_m=400,800"), parse_sweep_axis("walls.0.normal=[0,0,1]")};
  a.folder = "k400";
  a.values = {"400", "[0,0,1]"};
  SweepRun b;
  b.folder = "k800";
  b.values = {"800", "[0,0,1]"};
  b.status = "failed";
  b.message = "blew up, \"badly\"";
  b.metrics = {{"z", 6.0}, {"w_N", 2.5}};
  const std::string csv = sweep_csv(axes, {a, b});
  CHECK(csv ==
        "run,pairs.0.kn_N_m,walls.0.normal,status,error,E_Pa,gone,w_N,z\n"
        "k400,400,\"[0,0,1]\",completed,,4.5e+07,,,5.5\n"
        "k800,800,\"[0,0,1]\",failed,\"blew up, \"\"badly\"\"\",,,2.5,6\n");
}

TEST_CASE("a sweep axis whose values changed nothing is reported, naming the key and the runs", "[sweep]") {
  std::vector<SweepAxis> axes = {parse_sweep_axis("pairs.0.kn_N_m=400,800"), parse_sweep_axis("seed=1,2")};
  auto run = [](std::string folder, std::string k, std::string seed, std::map<std::string, double> m) {
    SweepRun r;
    r.folder = folder;
    r.values = {k, seed};
    r.status = "completed";
    r.metrics = m;
    return r;
  };
  // The seed changes nothing (a case whose source sets its own seed); the stiffness changes E
  std::vector<SweepRun> runs = {run("a", "400", "1", {{"E_Pa", 1.0}, {"z", 4.0}}),
                                run("b", "400", "2", {{"E_Pa", 1.0}, {"z", 4.0}}),
                                run("c", "800", "1", {{"E_Pa", 2.0}, {"z", 4.0}}),
                                run("d", "800", "2", {{"E_Pa", 2.0}, {"z", 4.0}})};
  auto w = identical_runs_warnings(axes, runs);
  REQUIRE(w.size() == 1);
  CHECK_THAT(w[0], Catch::StartsWith("`seed` changed nothing: runs a and b"));
  // A seed that changes the last digit of one metric is a real replicate
  runs[1].metrics["z"] = std::nextafter(4.0, 5.0);
  runs[3].metrics["E_Pa"] = 2.0000001;
  CHECK(identical_runs_warnings(axes, runs).empty());
  // A failed run is not compared
  runs[1].metrics["z"] = 4.0;
  runs[1].status = "failed";
  CHECK(identical_runs_warnings(axes, runs).empty());
}
