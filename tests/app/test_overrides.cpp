// `--set key.path=value` overrides: applied to the parsed case before the schema check, so a value
// from the command line meets exactly the checks of the file; refused key paths (unknown keys with
// the nearest one, indices past the end) and bad values are reported against the `--set` argument;
// the restart fingerprint covers them.
#include <catch2/catch.hpp>

#include "binary_io.h"
#include "case_file.h"
#include "overrides.h"

using namespace tiledem;

namespace {

const std::string kCase =
    "materials:\n"
    "  - {name: granule, density_kg_m3: 1650}\n"
    "  - {name: steel}\n"
    "pairs:\n"
    "  - {materials: [granule, granule], kn_N_m: 400, restitution: 0.5}\n"
    "  - {materials: [granule, steel], kn_N_m: 400, restitution: 0.5}\n"
    "sieve: {sizes_m: [0.001], passing_percent: [100]}\n"
    "sources:\n"
    "  - {name: feed, material: granule, lo_m: [0, 0, 0], hi_m: [0.01, 0.01, 0.01], count: 100}\n"
    "walls:\n"
    "  - {name: floor, kind: plane, material: steel, point_m: [0, 0, 0], normal: [0, 0, 1]}\n"
    "  - name: punch\n"
    "    kind: plane\n"
    "    material: steel\n"
    "    point_m: [0, 0, 0.02]\n"
    "    normal: [0, 0, -1]\n"
    "    motion: {kind: servo, direction: [0, 0, -1], speed_m_s: 0.1, target_high_N: 1, target_low_N: 0.1, cycles: 1}\n"
    "stages:\n"
    "  - {name: fill, kind: fill, sources: [feed], duration_s: 0.1}\n"
    "  - {name: rest, kind: settle, duration_s: 0.2}\n"
    "  - {name: press, kind: compress, walls: [punch], max_duration_s: 0.3}\n";

CaseConfig load(const std::vector<std::string>& sets) { return load_case_from_string(kCase, "case.yaml", "/b", sets); }

std::vector<std::string> problems(const std::vector<std::string>& sets) {
  try {
    load(sets);
  } catch (const CaseError& e) {
    std::vector<std::string> r;
    for (const CaseProblem& p : e.problems()) r.push_back(p.text());
    return r;
  }
  FAIL("the case loaded but should not have");
  return {};
}

std::string problem(const std::vector<std::string>& sets) {
  auto ps = problems(sets);
  INFO([&] { std::string s; for (auto& p : ps) s += p + "\n"; return s; }());
  REQUIRE(ps.size() == 1);
  return ps[0];
}

}  // namespace

TEST_CASE("overrides: --set splits key.path=value and refuses malformed arguments", "[overrides]") {
  Override o = parse_override("pairs.0.kn_N_m=400");
  CHECK(o.keys == std::vector<std::string>{"pairs", "0", "kn_N_m"});
  CHECK(o.value == "400");
  CHECK(o.path() == "pairs[0].kn_N_m");  // as the schema check writes it
  CHECK(parse_override("pairs[1].friction=0.3").path() == "pairs[1].friction");
  CHECK(parse_override("walls.0.normal=[0, 0, 1]").value == "[0, 0, 1]");
  CHECK(parse_override("description=a=b").value == "a=b");  // split at the first `=`
  CHECK_THROWS_WITH(parse_override("seed"), Catch::Contains("--set seed: expected key.path=value"));
  CHECK_THROWS_WITH(parse_override("=3"), Catch::Contains("empty"));
  CHECK_THROWS_WITH(parse_override("pairs..kn_N_m=3"), Catch::Contains("empty part"));
}

TEST_CASE("overrides: --set values replace the file's values and go through the schema", "[overrides]") {
  CaseConfig c = load({"pairs.0.kn_N_m=250", "stages.1.duration_s=0.5", "walls.1.motion.speed_m_s=0.3", "seed=7",
                       "walls.0.normal=[0, 1, 1]", "gravity_m_s2=[0, 0, -1]", "time_step.safety=0.02"});
  CHECK(c.pairs[0].kn_n_m == 250);
  CHECK(c.pairs[1].kn_n_m == 400);  // the other pair keeps its value
  CHECK(c.stages[1].duration_s == 0.5);
  CHECK(c.walls[1].motion.speed_m_s == 0.3);
  CHECK(c.seed == 7);
  CHECK(c.walls[0].normal.y == 1);
  CHECK(c.gravity.z == -1);
  CHECK(c.time_step.safety == 0.02);  // a map the file leaves out is created
  // An element of a vec3 that the file holds, and the last of two overrides of one key wins
  CaseConfig d = load({"walls.1.point_m.2=0.03", "seed=3", "seed=4"});
  CHECK(d.walls[1].point.z == 0.03);
  CHECK(d.seed == 4);
  // A whole list item, and a variant changed by its kind (its keys must then follow)
  CaseConfig e = load({"stages.1={name: rest, kind: settle, duration_s: 0.7}"});
  CHECK(e.stages[1].duration_s == 0.7);
}

TEST_CASE("overrides: `*` for an index sets every item of the list", "[overrides]") {
  CaseConfig c = load({"pairs.*.kn_N_m=250", "pairs.*.friction=0.3"});
  CHECK(c.pairs[0].kn_n_m == 250);
  CHECK(c.pairs[1].kn_n_m == 250);
  CHECK(c.pairs[1].friction == 0.3);
  // The problems of the file's checks under a wildcard path are the argument's
  const auto both = problems({"stages.*.max_duration_s=0.4"});  // stages 0 and 1 have a duration_s
  REQUIRE(both.size() == 2);
  CHECK_THAT(both[1], Catch::StartsWith("--set stages.*.max_duration_s=0.4: stages[1].max_duration_s: give only one of"));
  // A later override of one item wins over the wildcard, as for any two overrides of one key
  CaseConfig d = load({"pairs.*.kn_N_m=250", "pairs.1.kn_N_m=300"});
  CHECK(d.pairs[0].kn_n_m == 250);
  CHECK(d.pairs[1].kn_n_m == 300);
  // A bad value under a wildcard is reported against the argument, once per item it reached
  auto ps = problems({"pairs.*.kn_N_m=-1"});
  REQUIRE(ps.size() == 2);
  CHECK(ps[0] == "--set pairs.*.kn_N_m=-1: pairs[0].kn_N_m: -1 is out of range: must be > 0");
  CHECK(ps[1] == "--set pairs.*.kn_N_m=-1: pairs[1].kn_N_m: -1 is out of range: must be > 0");
  // `*` where there is no list
  CHECK(problem({"time_step.*=1"}) ==
        "--set time_step.*=1: time_step: `*` stands for every item of a list, but `time_step` is not a list in the case file");
  CHECK_THAT(problem({"pairs.*.kn_Nm=3"}), Catch::Contains("unknown key `kn_Nm` in `pairs[0]`, did you mean `kn_N_m`?"));
}

TEST_CASE("bad --set values are refused naming the argument, with the file's checks", "[overrides]") {
  CHECK(problem({"pairs.0.kn_N_m=abc"}) == "--set pairs.0.kn_N_m=abc: pairs[0].kn_N_m: expected a number, got `abc`");
  CHECK(problem({"pairs.0.kn_N_m=-5"}) == "--set pairs.0.kn_N_m=-5: pairs[0].kn_N_m: -5 is out of range: must be > 0");
  CHECK(problem({"walls.0.normal=[0, 0]"}) ==
        "--set walls.0.normal=[0, 0]: walls[0].normal: expected a vector [x, y, z] of three numbers, got a list");
  // Semantic checks too: a name that refers to nothing
  CHECK(problem({"stages.0.sources.0=fed"}) ==
        "--set stages.0.sources.0=fed: stages[0].sources[0]: unknown source `fed`, did you mean `feed`?");
  // A key of another variant: the schema check's message
  CHECK_THAT(problem({"walls.0.motion.speed_m_s=1"}),
             Catch::StartsWith("--set walls.0.motion.speed_m_s=1: walls[0].motion.speed_m_s: key `speed_m_s` is not used when `kind` is `fixed`"));
  // Not valid YAML
  CHECK_THAT(problem({"walls.0.normal=[0, 0"}), Catch::StartsWith("--set walls.0.normal=[0, 0: walls[0].normal: the value is not valid YAML"));
}

TEST_CASE("overrides: --set key paths are checked against the schema and the file", "[overrides]") {
  CHECK(problem({"pairs.0.kn_Nm=3"}) ==
        "--set pairs.0.kn_Nm=3: pairs[0].kn_Nm: unknown key `kn_Nm` in `pairs[0]`, did you mean `kn_N_m`?");
  CHECK(problem({"sed=3"}) == "--set sed=3: sed: unknown key `sed` at the top level, did you mean `seed`?");
  CHECK(problem({"pairs.2.kn_N_m=3"}) ==
        "--set pairs.2.kn_N_m=3: pairs[2]: index 2 is past the end of `pairs` (2 items in the case file)");
  CHECK(problem({"pairs.x.kn_N_m=3"}) ==
        "--set pairs.x.kn_N_m=3: pairs.x: `pairs` is a list of maps: the next part of the key path must be an index 0, 1, ..., not `x`");
  CHECK(problem({"seed.x=3"}) == "--set seed.x=3: seed.x: `seed` is an integer: the key path ends there");
  CHECK(problem({"walls.0.point_m.3=1"}) ==
        "--set walls.0.point_m.3=1: walls[0].point_m[3]: index 3 is past the end of `walls[0].point_m` (3 items in the case file)");
  CHECK_THAT(problem({"gravity_m_s2.2=-1"}), Catch::Contains("is not in the case file: set the whole vec3"));
  // Every problem at once, those of the file's checks after those of the key paths
  auto ps = problems({"pairs.0.kn_N_m=abc", "sed=3", "pairs.9.friction=1"});
  REQUIRE(ps.size() == 3);
  CHECK_THAT(ps[0], Catch::StartsWith("--set sed=3:"));
  CHECK_THAT(ps[1], Catch::StartsWith("--set pairs.9.friction=1:"));
  CHECK_THAT(ps[2], Catch::StartsWith("--set pairs.0.kn_N_m=abc:"));
}

TEST_CASE("problems of the file keep file:line:col when overrides are given", "[overrides]") {
  std::string bad = kCase;
  bad.replace(bad.find("duration_s: 0.2"), 15, "duration_s: -1");
  try {
    load_case_from_string(bad, "case.yaml", "/b", {"seed=3"});
    FAIL("loaded");
  } catch (const CaseError& e) {
    REQUIRE(e.problems().size() == 1);
    CHECK(e.problems()[0].text() == "case.yaml:20:44: stages[1].duration_s: -1 is out of range: must be >= 0");
  }
}

TEST_CASE("the restart fingerprint covers the overrides", "[overrides]") {
  // Without overrides it is that of the case text (checkpoints written before --set existed still match)
  CHECK(case_fingerprint(kCase, {}) == binary::fnv1a64(kCase));
  CHECK(case_fingerprint(kCase, {"seed=3"}) != case_fingerprint(kCase, {}));
  CHECK(case_fingerprint(kCase, {"seed=3"}) != case_fingerprint(kCase, {"seed=4"}));
  CHECK(case_fingerprint(kCase, {"seed=3", "pairs.0.kn_N_m=1"}) != case_fingerprint(kCase, {"pairs.0.kn_N_m=1", "seed=3"}));
  CHECK(set_args({"seed=3", "walls.0.normal=[0, 0, 1]"}) == " --set seed=3 --set 'walls.0.normal=[0, 0, 1]'");
}

TEST_CASE("overrides: `~key.path` removes a key the file gives", "[overrides]") {
  // Removed, a key takes its default, as if the file left it out (the schema's `seed` default is 1)
  const std::string seeded = kCase + "seed: 9\n";
  auto with = [&](const std::vector<std::string>& sets) { return load_case_from_string(seeded, "case.yaml", "/b", sets); };
  CHECK(with({}).seed == 9);
  CHECK(with({"~seed"}).seed == 1);
  // A removal under `*`: the items that have the key lose it, those without are left as they are
  // (stage 2 gives max_duration_s only)
  CaseConfig c = load({"~stages.*.duration_s", "stages.0.max_duration_s=0.1", "stages.1.max_duration_s=0.2",
                        "stages.1.ke_per_granule_J=1e-9"});
  CHECK(c.stages[1].duration_s == 0);
  CHECK(c.stages[1].max_duration_s == 0.2);
  CHECK(c.stages[2].max_duration_s == 0.3);
  CHECK(load({}).stages[1].duration_s == 0.2);
  // A removal, then a value of another key that the removed one excluded (two ways to give the damping)
  CaseConfig d = load({"~pairs.*.restitution", "pairs.*.damping_Ns_m=0.001"});
  CHECK(!d.pairs[0].restitution);
  CHECK(*d.pairs[1].damping_ns_m == 0.001);
  CHECK(problems({"pairs.*.damping_Ns_m=0.001"}).size() == 2);  // without the removal: both given, refused
  // Refused: a key the file does not give, a value, an empty path, a list item, an unknown key, and a
  // required key removed (the file's check, reported against the argument)
  CHECK(problem({"~seed"}) == "--set ~seed: seed: `seed` is not in the case file: there is nothing to remove");
  CHECK(problem({"~time_step.safety"}) ==
        "--set ~time_step.safety: time_step: `time_step` is not in the case file: there is nothing to remove under it");
  CHECK_THROWS_WITH(parse_override("~seed=3"), Catch::Contains("--set ~seed=3: a removal takes no value"));
  CHECK_THROWS_WITH(parse_override("~"), Catch::Contains("the key path after `~` is empty"));
  CHECK_THAT(problem({"~pairs.0"}), Catch::Contains("a removal names a map key"));
  CHECK_THAT(problem({"~pairs.0.kn_Nm"}), Catch::Contains("unknown key `kn_Nm` in `pairs[0]`, did you mean `kn_N_m`?"));
  CHECK(problem({"~sources.0.material"}) == "--set ~sources.0.material: sources[0].material: missing required key `material`");
  // It is part of the fingerprint and quoted for the shell
  CHECK(case_fingerprint(seeded, {"~seed"}) != case_fingerprint(seeded, {}));
  CHECK(set_args({"~seed"}) == " --set '~seed'");
}
