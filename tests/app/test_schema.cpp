// The schema itself: word distances and suggestions, unit suffixes, the generic validator on small
// hand-built schemas, the self-consistency of the case schema, and the generated reference
// docs/case-file.md (which must equal schema_markdown(), so it cannot go stale).
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

#include "schema.h"

using namespace tiledem;

namespace {

std::vector<CaseProblem> check(const std::string& yaml, const SchemaNode& schema) {
  std::vector<CaseProblem> out;
  validate_node(YAML::Load(yaml), schema, "t.yaml", "", out);
  return out;
}

std::string all_text(const std::vector<CaseProblem>& ps) {
  std::string s;
  for (const CaseProblem& p : ps) s += p.text() + "\n";
  return s;
}

}  // namespace

TEST_CASE("edit distance counts insertions, deletions, substitutions and swaps", "[schema]") {
  CHECK(edit_distance("", "") == 0);
  CHECK(edit_distance("abc", "") == 3);
  CHECK(edit_distance("kitten", "sitting") == 3);
  CHECK(edit_distance("friction", "frcition") == 1);  // swap of neighbours
  CHECK(edit_distance("friction", "frction") == 1);
  CHECK(edit_distance("ca", "abc") == 3);  // optimal string alignment, not unrestricted Damerau
}

TEST_CASE("nearest word: close typos, unit suffix mistakes, nothing for far words", "[schema]") {
  std::vector<std::string> keys = {"friction", "friction_angle_deg", "density_kg_m3", "amplitude_m", "kn_N_m"};
  CHECK(nearest_word("frction", keys) == "friction");
  CHECK(nearest_word("fricton_angle_deg", keys) == "friction_angle_deg");
  CHECK(nearest_word("density", keys) == "density_kg_m3");          // unit suffix left out
  CHECK(nearest_word("density_g_cm3", keys) == "density_kg_m3");    // other unit
  CHECK(nearest_word("amplitude_mm", keys) == "amplitude_m");
  CHECK(nearest_word("kn", keys) == "kn_N_m");
  CHECK(nearest_word("hertzian", {"linear", "hertz"}) == "hertz");  // one starts the other
  CHECK(nearest_word("velocity", keys).empty());
  CHECK(nearest_word("friction", keys).empty());  // exact: nothing to suggest
  // One third of the length: 4 edits are accepted for a 12-letter word, not 5
  CHECK(nearest_word("abcdefghijkl", {"abcdefghWXYZ"}) == "abcdefghWXYZ");
  CHECK(nearest_word("abcdefghijkl", {"abcdefgVWXYZ"}).empty());
}

TEST_CASE("unit suffixes give the unit, longest suffix first", "[schema]") {
  CHECK(unit_of_key("kn_N_m") == "N/m");
  CHECK(unit_of_key("density_kg_m3") == "kg/m^3");
  CHECK(unit_of_key("gravity_m_s2") == "m/s^2");
  CHECK(unit_of_key("velocity_m_s") == "m/s");
  CHECK(unit_of_key("mass_kg") == "kg");
  CHECK(unit_of_key("t_s") == "s");
  CHECK(unit_of_key("damping_Ns_m") == "N s/m");
  CHECK(unit_of_key("cohesion_energy_J_m3") == "J/m^3");
  CHECK(unit_of_key("passing_percent") == "%");
  CHECK(unit_of_key("frequency_Hz") == "Hz");
  CHECK(unit_of_key("friction") == "");
  CHECK(unit_of_key("_m") == "");  // a suffix alone is no key
  CHECK(strip_unit_suffix("kinetic_energy_J") == "kinetic_energy");
  CHECK(strip_unit_suffix("seed") == "seed");
}

TEST_CASE("numbers parse as YAML writes them, whatever the locale", "[schema]") {
  double v = 0;
  CHECK((parse_number("1.5", v) && v == 1.5));
  CHECK((parse_number("-2e-3", v) && v == -2e-3));
  CHECK((parse_number("+4", v) && v == 4));
  CHECK((parse_number(".5", v) && v == 0.5));
  CHECK((parse_number("1E6", v) && v == 1e6));
  CHECK((parse_number("nan", v) && std::isnan(v)));
  CHECK_FALSE(parse_number("", v));
  CHECK_FALSE(parse_number("+", v));
  CHECK_FALSE(parse_number("+-1", v));
  CHECK_FALSE(parse_number("1,5", v));
  CHECK_FALSE(parse_number("1.5 ", v));
  CHECK_FALSE(parse_number(" 1.5", v));
  CHECK_FALSE(parse_number("0x10", v));
  CHECK_FALSE(parse_number("1e999", v));
}

TEST_CASE("problem text is file:line:col: path: message", "[schema]") {
  CHECK(CaseProblem{"a.yaml", 3, 7, "walls[2].motion.amplitude_m", "bad"}.text() ==
        "a.yaml:3:7: walls[2].motion.amplitude_m: bad");
  CHECK(CaseProblem{"a.yaml", 0, 0, "", "cannot read"}.text() == "a.yaml: cannot read");
  CaseError e({{"a.yaml", 1, 1, "x", "one"}, {"a.yaml", 2, 1, "y", "two"}});
  CHECK(std::string(e.what()) == "a.yaml:1:1: x: one\na.yaml:2:1: y: two");
  CHECK(e.problems().size() == 2);
}

TEST_CASE("validator: types, ranges, lists, enums", "[schema]") {
  SchemaNode s = map_key("", "",
                         {number_key("length_m", "a length").above(0).at_most(2),
                          integer_key("count", "a count").at_least(1),
                          bool_key("flag", "a flag"),
                          vec3_key("point_m", "a point"),
                          enum_key("law", {"linear", "hertz"}, "a law"),
                          list_key("sizes_m", "sizes", number_key("", "").above(0)).items(1, 3),
                          string_key("name", "a name").req()});

  CHECK(check("name: a\nlength_m: 1.5\ncount: 3\nflag: true\npoint_m: [1, 2, 3e-3]\nlaw: hertz\nsizes_m: [1]\n", s).empty());

  auto ps = check("name: a\nlength_m: 0\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:2:11: length_m: 0 is out of range: must be in (0, 2]");

  ps = check("name: a\nlength_m: \"1.5\"\ncount: 2.5\nflag: yes\npoint_m: [1, 2]\nlaw: hertzz\nsizes_m: [1, -1, 2, 3]\n", s);
  std::string t = all_text(ps);
  CHECK_THAT(t, Catch::Contains("t.yaml:2:11: length_m: expected a number, got the quoted string \"1.5\""));
  CHECK_THAT(t, Catch::Contains("t.yaml:3:8: count: expected a whole number, got `2.5`"));
  CHECK_THAT(t, Catch::Contains("t.yaml:4:7: flag: expected true or false, got `yes`"));
  CHECK_THAT(t, Catch::Contains("t.yaml:5:10: point_m: expected a vector [x, y, z] of three numbers, got a list"));
  CHECK_THAT(t, Catch::Contains("t.yaml:6:6: law: unknown value `hertzz`, did you mean `hertz`? (one of `linear`, `hertz`)"));
  CHECK_THAT(t, Catch::Contains("t.yaml:7:10: sizes_m: has 4 items, expected 1 to 3 items"));
  CHECK_THAT(t, Catch::Contains("t.yaml:7:14: sizes_m[1]: -1 is out of range: must be > 0"));
  CHECK(ps.size() == 7);

  ps = check("length_m: 1\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:1:1: name: missing required key `name`");

  ps = check("name: a\ncount: .nan\nlength_m: .inf\n", s);
  CHECK(ps.size() == 2);  // not finite: refused
}

TEST_CASE("validator: unknown keys, duplicates, empty values, alternatives", "[schema]") {
  SchemaNode s = map_key("", "",
                         {number_key("friction", "mu").def("0.5"), number_key("friction_angle_deg", "phi"),
                          number_key("restitution", "e"), number_key("damping_Ns_m", "eta")});
  s.one_of({"restitution", "damping_Ns_m"});
  s.at_most_one_of({"friction", "friction_angle_deg"});

  auto ps = check("restitution: 0.5\nfriciton: 0.3\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:2:1: friciton: unknown key `friciton`, did you mean `friction`?");

  ps = check("restitution: 0.5\nzzz: 1\n", s);
  REQUIRE(ps.size() == 1);
  CHECK_THAT(ps[0].message, Catch::Contains("valid keys here: `friction`, `friction_angle_deg`"));

  ps = check("restitution: 0.5\nrestitution: 0.6\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:2:1: restitution: duplicate key `restitution` (first given at line 1)");

  ps = check("friction: 0.3\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:1:1: give one of `restitution` or `damping_Ns_m`");

  ps = check("restitution: 0.5\nfriction: 0.3\nfriction_angle_deg: 20\ndamping_Ns_m: 1\n", s);
  std::string t = all_text(ps);
  CHECK_THAT(t, Catch::Contains("t.yaml:3:1: friction_angle_deg: give only one of `friction` and `friction_angle_deg` (`friction` is given at line 2)"));
  CHECK_THAT(t, Catch::Contains("t.yaml:4:1: damping_Ns_m: give only one of `restitution` and `damping_Ns_m` (`restitution` is given at line 1)"));

  ps = check("restitution:\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:1:1: restitution: `restitution` has no value (leave the key out to use the default)");

  ps = check("[1, 2]\n", s);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].message == "expected a map of `key: value` entries, got a list");
}

TEST_CASE("validator: variant keys depend on the kind", "[schema]") {
  SchemaNode m = map_key("", "", {enum_key("kind", {"fixed", "oscillation", "servo"}, "k").def("fixed")});
  m.variant_key = "kind";
  m.variant("fixed", "", {});
  m.variant("oscillation", "", {number_key("amplitude_m", "a").req(), number_key("frequency_Hz", "f").req()});
  m.variant("servo", "", {number_key("speed_m_s", "v").req()});
  SchemaNode root = map_key("", "", {list_key("walls", "", map_key("", "", {m}))});
  root.fields[0].item().fields[0].key = "motion";

  auto ps = check("walls:\n  - motion:\n      kind: oscillation\n      amplitude_m: 0.001\n", root);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:3:7: walls[0].motion.frequency_Hz: missing required key `frequency_Hz` (needed when `kind` is `oscillation`)");

  ps = check("walls:\n  - motion: {kind: servo, speed_m_s: 1, amplitude_m: 2}\n", root);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].text() == "t.yaml:2:41: walls[0].motion.amplitude_m: key `amplitude_m` is not used when `kind` is `servo` (it belongs to kind `oscillation`)");

  // A bad kind is reported once; the keys of the other kinds do not cascade
  ps = check("walls:\n  - motion: {kind: serov, speed_m_s: 1}\n", root);
  REQUIRE(ps.size() == 1);
  CHECK_THAT(ps[0].text(), Catch::Contains("walls[0].motion.kind: unknown value `serov`, did you mean `servo`?"));

  // The default kind applies when `kind` is left out
  ps = check("walls:\n  - motion: {speed_m_s: 1}\n", root);
  REQUIRE(ps.size() == 1);
  CHECK_THAT(ps[0].message, Catch::Contains("is not used when `kind` is `fixed`"));
}

TEST_CASE("case schema is self-consistent", "[schema]") {
  // Every default is valid for its own key; enum variants match the choices; docs everywhere
  std::function<void(const SchemaNode&, const std::string&)> walk = [&](const SchemaNode& n, const std::string& path) {
    INFO("key " << path);
    if (!path.empty() && path.back() != ']') CHECK_FALSE(n.doc.empty());
    if (!n.default_yaml.empty()) {
      std::vector<CaseProblem> ps;
      validate_node(YAML::Load(n.default_yaml), n, "default", path, ps);
      CHECK(all_text(ps) == "");
      CHECK_FALSE(n.required);
    }
    if (n.type == ValueType::list) REQUIRE(n.fields.size() == 1);
    if (!n.variant_key.empty()) {
      const SchemaNode* k = n.field(n.variant_key);
      REQUIRE(k);
      REQUIRE(k->choices.size() == n.variants.size());
      for (std::size_t i = 0; i < n.variants.size(); ++i) CHECK(k->choices[i] == n.variants[i].value);
    }
    auto key_ok = [](const std::string& k) {
      for (char c : k)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
      return !k.empty();
    };
    for (const SchemaNode& f : n.fields) {
      if (n.type == ValueType::map) CHECK(key_ok(f.key));
      walk(f, n.type == ValueType::list ? path + "[]" : (path.empty() ? f.key : path + "." + f.key));
    }
    for (const SchemaVariant& v : n.variants) {
      CHECK_FALSE(v.doc.empty());
      for (const SchemaNode& f : v.fields) walk(f, path + "." + f.key);
      for (const KeyGroup& g : v.groups)
        for (const std::string& k : g.keys) CHECK(n.field(k, v.value));
    }
    for (const KeyGroup& g : n.groups)
      for (const std::string& k : g.keys) CHECK(n.field(k));
  };
  walk(case_schema(), "");
}

TEST_CASE("docs/case-file.md is the generated reference", "[schema][docs]") {
  const std::string path = std::string(TILEDEM_SOURCE_DIR) + "/docs/case-file.md";
  const std::string generated = schema_markdown() + "\n";
  if (const char* u = std::getenv("TILEDEM_UPDATE_DOCS"); u && std::string(u) == "1") {
    std::ofstream(path, std::ios::binary) << generated;
    WARN("rewrote " << path);
  }
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  std::ostringstream committed;
  committed << in.rdbuf();
  // On a difference, show the first line that differs rather than both whole texts
  std::istringstream a(committed.str()), b(generated);
  std::string la, lb;
  int line = 0;
  bool same = committed.str() == generated;
  while (!same && (std::getline(a, la) ? 1 : 0) + (std::getline(b, lb) ? 1 : 0) > 0 && ++line)
    if (la != lb) break;
  INFO("docs/case-file.md is stale: regenerate with TILEDEM_UPDATE_DOCS=1 test_app \"[docs]\"\n"
       << "first difference at line " << line << ":\n  committed: " << la << "\n  generated: " << lb);
  CHECK(same);

  // It documents every kind of key, with units and defaults
  CHECK_THAT(generated, Catch::Contains("| `kn_N_m` | number | N/m | `400` | > 0 |"));
  CHECK_THAT(generated, Catch::Contains("## `walls[].motion`"));
  CHECK_THAT(generated, Catch::Contains("### `walls[].motion kind: servo`"));
  CHECK_THAT(generated, Catch::Contains("Exactly one of `restitution` and `damping_Ns_m`."));
}
