#include "schema.h"

#include "contact_params.h"
#include "fluid.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include "observer.h"
#include "stage.h"

namespace tiledem {

// ---- Problems ------------------------------------------------------------------------------------

std::string CaseProblem::text() const {
  std::string s = file;
  if (line > 0) {
    s += (s.empty() ? "" : ":") + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  if (!s.empty()) s += ": ";
  if (!path.empty()) s += path + ": ";
  return s + message;
}

namespace {
std::string join_problems(const std::vector<CaseProblem>& problems) {
  if (problems.empty()) return "invalid case file";
  std::string s;
  for (const CaseProblem& p : problems) s += (s.empty() ? "" : "\n") + p.text();
  return s;
}
}  // namespace

CaseError::CaseError(std::vector<CaseProblem> problems)
    : std::runtime_error(join_problems(problems)), problems_(std::move(problems)) {}

// ---- Schema nodes --------------------------------------------------------------------------------

const SchemaNode* SchemaNode::field(const std::string& name, const std::string& variant_value) const {
  for (const SchemaNode& f : fields)
    if (f.key == name) return &f;
  if (const SchemaVariant* v = find_variant(variant_value))
    for (const SchemaNode& f : v->fields)
      if (f.key == name) return &f;
  return nullptr;
}

const SchemaVariant* SchemaNode::find_variant(const std::string& value) const {
  for (const SchemaVariant& v : variants)
    if (v.value == value) return &v;
  return nullptr;
}

namespace {
SchemaNode make_node(std::string key, ValueType type, std::string doc) {
  SchemaNode n;
  n.key = std::move(key);
  n.type = type;
  n.doc = std::move(doc);
  return n;
}
}  // namespace

SchemaNode number_key(std::string key, std::string doc) { return make_node(std::move(key), ValueType::number, std::move(doc)); }
SchemaNode integer_key(std::string key, std::string doc) { return make_node(std::move(key), ValueType::integer, std::move(doc)); }
SchemaNode bool_key(std::string key, std::string doc) { return make_node(std::move(key), ValueType::boolean, std::move(doc)); }
SchemaNode string_key(std::string key, std::string doc) { return make_node(std::move(key), ValueType::string, std::move(doc)); }
SchemaNode vec3_key(std::string key, std::string doc) { return make_node(std::move(key), ValueType::vec3, std::move(doc)); }

SchemaNode enum_key(std::string key, std::vector<std::string> choices, std::string doc) {
  SchemaNode n = make_node(std::move(key), ValueType::enumeration, std::move(doc));
  n.choices = std::move(choices);
  return n;
}

SchemaNode map_key(std::string key, std::string doc, std::vector<SchemaNode> fields) {
  SchemaNode n = make_node(std::move(key), ValueType::map, std::move(doc));
  n.fields = std::move(fields);
  return n;
}

SchemaNode list_key(std::string key, std::string doc, SchemaNode item) {
  SchemaNode n = make_node(std::move(key), ValueType::list, std::move(doc));
  item.key.clear();
  n.fields.push_back(std::move(item));
  return n;
}

SchemaNode list_of_maps_key(std::string key, std::string doc, std::vector<SchemaNode> fields) {
  return list_key(std::move(key), std::move(doc), map_key("", "", std::move(fields)));
}

// ---- Words and units -----------------------------------------------------------------------------

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // Optimal string alignment: Levenshtein plus transposition of two adjacent characters
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

const std::vector<std::pair<std::string, std::string>>& unit_suffixes() {
  static const std::vector<std::pair<std::string, std::string>> table = [] {
    std::vector<std::pair<std::string, std::string>> t = {
        {"_Pa_s", "Pa s"}, {"_kg_m3", "kg/m^3"}, {"_kg_m2", "kg/m^2"}, {"_J_m3", "J/m^3"}, {"_Ns_m", "N s/m"}, {"_m_s2", "m/s^2"},
        {"_rad_s", "rad/s"},  {"_m_s", "m/s"},    {"_N_m", "N/m"},    {"_Nm", "N m"},
        {"_percent", "%"},    {"_Hz", "Hz"},      {"_Pa", "Pa"},      {"_deg", "degree"},
        {"_rad", "rad"},      {"_kg", "kg"},      {"_m2", "m^2"},     {"_m3", "m^3"},
        {"_J", "J"},          {"_N", "N"},        {"_W", "W"},        {"_s", "s"},
        {"_m", "m"}};
    std::stable_sort(t.begin(), t.end(),
                     [](const auto& x, const auto& y) { return x.first.size() > y.first.size(); });
    return t;
  }();
  return table;
}

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

bool parse_number(const std::string& text, double& value) {
  const char* first = text.data();
  const char* last = first + text.size();
  const bool plus = first != last && *first == '+';
  if (plus) ++first;  // from_chars takes no plus sign
  if (first == last || *first == '+' || (plus && *first == '-')) return false;
  auto r = std::from_chars(first, last, value);
  return r.ec == std::errc() && r.ptr == last;
}

std::string unit_of_key(const std::string& key) {
  for (const auto& [suffix, unit] : unit_suffixes())
    if (ends_with(key, suffix)) return unit;
  return "";
}

std::string strip_unit_suffix(const std::string& key) {
  for (const auto& [suffix, unit] : unit_suffixes())
    if (ends_with(key, suffix)) return key.substr(0, key.size() - suffix.size());
  return key;
}

std::string nearest_word(const std::string& word, const std::vector<std::string>& candidates) {
  if (std::find(candidates.begin(), candidates.end(), word) != candidates.end()) return "";

  // Nearest by edit distance, when near enough
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const std::string& c : candidates) {
    std::size_t d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  if (!best.empty() && best_d > 0 && (best_d <= 2 || 3 * best_d <= word.size())) return best;

  // One is the start of the other: `hertzian` -> `hertz`, `dens` -> `density_kg_m3`
  if (word.size() >= 3)
    for (const std::string& c : candidates)
      if (c.size() >= 3 && c != word && (c.compare(0, word.size(), word) == 0 || word.compare(0, c.size(), c) == 0))
        return c;

  // Same name with a missing or different unit suffix: `density` -> `density_kg_m3`
  std::string by_unit;
  for (const std::string& c : candidates) {
    std::string base = strip_unit_suffix(c);
    if (base == c) continue;
    bool same = word == base || (word.size() > base.size() + 1 && word.compare(0, base.size() + 1, base + "_") == 0);
    if (same && base.size() > strip_unit_suffix(by_unit).size()) by_unit = c;
  }
  return by_unit;
}

// ---- Type names and ranges (messages and docs) ---------------------------------------------------

std::string type_name(const SchemaNode& node) {
  switch (node.type) {
    case ValueType::number: return "number";
    case ValueType::integer: return "integer";
    case ValueType::boolean: return "boolean";
    case ValueType::string: return "string";
    case ValueType::vec3: return "vec3";
    case ValueType::enumeration: return "enum";
    case ValueType::map: return "map";
    case ValueType::list: {
      const SchemaNode& it = node.item();
      switch (it.type) {
        case ValueType::vec3: return "list of vec3";
        case ValueType::map: return "list of maps";
        case ValueType::list: return "list of lists";
        default: return "list of " + type_name(it) + "s";
      }
    }
  }
  return "?";
}

namespace {

std::string fmt_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// "> 0", "in [0, 0.5)", "<= 100", or "" when unbounded.
std::string range_text(const SchemaNode& n) {
  if (n.min && n.max)
    return "in " + std::string(n.min_open ? "(" : "[") + fmt_number(*n.min) + ", " + fmt_number(*n.max) +
           (n.max_open ? ")" : "]");
  if (n.min) return std::string(n.min_open ? "> " : ">= ") + fmt_number(*n.min);
  if (n.max) return std::string(n.max_open ? "< " : "<= ") + fmt_number(*n.max);
  return "";
}

std::string count_text(const SchemaNode& n) {
  if (n.min_items && n.max_items == n.min_items) return "exactly " + std::to_string(n.min_items) + " items";
  if (n.min_items && n.max_items)
    return std::to_string(n.min_items) + " to " + std::to_string(n.max_items) + " items";
  if (n.min_items) return "at least " + std::to_string(n.min_items) + (n.min_items == 1 ? " item" : " items");
  if (n.max_items) return "at most " + std::to_string(n.max_items) + " items";
  return "";
}

std::string join_quoted(const std::vector<std::string>& words, const std::string& last_sep) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i) s += (i + 1 == words.size()) ? last_sep : ", ";
    s += "`" + words[i] + "`";
  }
  return s;
}

// ---- Validation ----------------------------------------------------------------------------------

struct Where {
  int line = 0, column = 0;
};

Where where(const YAML::Node& n) {
  YAML::Mark m = n.Mark();
  if (m.is_null() || m.line < 0) return {};
  return {m.line + 1, m.column + 1};
}

void problem(std::vector<CaseProblem>& out, const std::string& file, Where w, const std::string& path,
             std::string message) {
  out.push_back({file, w.line, w.column, path, std::move(message)});
}

std::string child_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// What the user wrote, for "expected X, got Y" messages.
std::string describe(const YAML::Node& n) {
  if (n.IsNull()) return "no value";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  if (n.IsScalar()) {
    std::string s = n.Scalar();
    if (s.size() > 40) s = s.substr(0, 37) + "...";
    return (n.Tag() == "!" ? "the quoted string \"" : "`") + s + (n.Tag() == "!" ? "\"" : "`");
  }
  return "an undefined value";
}

bool is_plain_scalar(const YAML::Node& n) { return n.IsScalar() && n.Tag() != "!"; }

bool parse_finite(const std::string& s, double& v) { return parse_number(s, v) && std::isfinite(v); }

bool parse_int(const std::string& s, long long& v) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return end && *end == '\0' && errno == 0;
}

void check_range(double v, const SchemaNode& schema, const std::string& file, Where w,
                 const std::string& path, std::vector<CaseProblem>& out) {
  bool low = schema.min && (schema.min_open ? !(v > *schema.min) : !(v >= *schema.min));
  bool high = schema.max && (schema.max_open ? !(v < *schema.max) : !(v <= *schema.max));
  if (low || high) problem(out, file, w, path, fmt_number(v) + " is out of range: must be " + range_text(schema));
}

void validate_map(const YAML::Node& value, const SchemaNode& schema, const std::string& file,
                  const std::string& path, std::vector<CaseProblem>& out) {
  // Collect the entries, refusing duplicate and non-name keys
  struct Entry {
    std::string name;
    YAML::Node key, value;
  };
  std::vector<Entry> entries;
  for (auto it = value.begin(); it != value.end(); ++it) {
    YAML::Node k = it->first, v = it->second;
    if (!k.IsScalar()) {
      problem(out, file, where(k), path, "a key must be a plain name, got " + describe(k));
      continue;
    }
    auto dup = std::find_if(entries.begin(), entries.end(), [&](const Entry& e) { return e.name == k.Scalar(); });
    if (dup != entries.end()) {
      problem(out, file, where(k), child_path(path, k.Scalar()),
              "duplicate key `" + k.Scalar() + "` (first given at line " + std::to_string(where(dup->key).line) + ")");
      continue;
    }
    entries.push_back({k.Scalar(), k, v});
  }
  auto find_entry = [&](const std::string& name) -> const Entry* {
    for (const Entry& e : entries)
      if (e.name == name) return &e;
    return nullptr;
  };

  // Which variant applies (e.g. `kind: servo`)
  const SchemaVariant* variant = nullptr;
  bool variant_unknown = false;
  if (!schema.variant_key.empty()) {
    const Entry* e = find_entry(schema.variant_key);
    const SchemaNode* vk = schema.field(schema.variant_key);
    if (e && e->value.IsScalar()) variant = schema.find_variant(e->value.Scalar());
    else if (!e && vk && !vk->default_yaml.empty()) variant = schema.find_variant(vk->default_yaml);
    variant_unknown = variant == nullptr;
  }
  const std::string variant_value = variant ? variant->value : "";

  // Check every entry against its field schema
  for (const Entry& e : entries) {
    const std::string p = child_path(path, e.name);
    const SchemaNode* f = schema.field(e.name, variant_value);
    if (!f) {
      std::vector<std::string> owners;
      for (const SchemaVariant& v : schema.variants)
        for (const SchemaNode& vf : v.fields)
          if (vf.key == e.name) owners.push_back(v.value);
      if (!owners.empty()) {
        if (variant_unknown) continue;  // the bad `kind` is reported; do not cascade
        problem(out, file, where(e.key), p,
                "key `" + e.name + "` is not used when `" + schema.variant_key + "` is `" + variant_value +
                    "` (it belongs to " + schema.variant_key + " " + join_quoted(owners, " or ") + ")");
        continue;
      }
      std::vector<std::string> valid;
      for (const SchemaNode& c : schema.fields) valid.push_back(c.key);
      if (variant)
        for (const SchemaNode& c : variant->fields) valid.push_back(c.key);
      std::string near = nearest_word(e.name, valid);
      std::string msg = "unknown key `" + e.name + "`";
      if (!near.empty()) msg += ", did you mean `" + near + "`?";
      else msg += "; valid keys here: " + join_quoted(valid, ", ");
      problem(out, file, where(e.key), p, msg);
      continue;
    }
    if (e.value.IsNull()) {
      problem(out, file, where(e.key), p,
              "`" + e.name + "` has no value" + (f->required ? "" : " (leave the key out to use the default)"));
      continue;
    }
    validate_node(e.value, *f, file, p, out);
  }

  // Required keys and alternative groups, common and of the variant
  auto check_required = [&](const std::vector<SchemaNode>& fields, const std::string& because) {
    for (const SchemaNode& f : fields)
      if (f.required && !find_entry(f.key))
        problem(out, file, where(value), child_path(path, f.key), "missing required key `" + f.key + "`" + because);
  };
  auto check_groups = [&](const std::vector<KeyGroup>& groups, const std::string& because) {
    for (const KeyGroup& g : groups) {
      std::vector<const Entry*> present;
      for (const std::string& k : g.keys)
        if (const Entry* e = find_entry(k)) present.push_back(e);
      if (g.exactly_one && present.empty())
        problem(out, file, where(value), path, "give one of " + join_quoted(g.keys, " or ") + because);
      if (present.size() > 1)
        problem(out, file, where(present[1]->key), child_path(path, present[1]->name),
                "give only one of " + join_quoted(g.keys, " and ") + " (`" + present[0]->name +
                    "` is given at line " + std::to_string(where(present[0]->key).line) + ")");
    }
  };
  check_required(schema.fields, "");
  check_groups(schema.groups, "");
  if (variant) {
    std::string because = " (needed when `" + schema.variant_key + "` is `" + variant->value + "`)";
    check_required(variant->fields, because);
    check_groups(variant->groups, because);
  }
}

}  // namespace

void validate_node(const YAML::Node& value, const SchemaNode& schema, const std::string& file,
                   const std::string& path, std::vector<CaseProblem>& out) {
  const Where w = where(value);
  switch (schema.type) {
    case ValueType::number: {
      double v = 0;
      if (!is_plain_scalar(value) || !parse_finite(value.Scalar(), v)) {
        problem(out, file, w, path, "expected a number, got " + describe(value));
        return;
      }
      check_range(v, schema, file, w, path, out);
      return;
    }
    case ValueType::integer: {
      long long v = 0;
      if (!is_plain_scalar(value) || !parse_int(value.Scalar(), v)) {
        problem(out, file, w, path, "expected a whole number, got " + describe(value));
        return;
      }
      check_range(static_cast<double>(v), schema, file, w, path, out);
      return;
    }
    case ValueType::boolean: {
      static const std::vector<std::string> ok = {"true", "false", "True", "False", "TRUE", "FALSE"};
      if (!is_plain_scalar(value) || std::find(ok.begin(), ok.end(), value.Scalar()) == ok.end())
        problem(out, file, w, path, "expected true or false, got " + describe(value));
      return;
    }
    case ValueType::string:
      if (!value.IsScalar()) problem(out, file, w, path, "expected a string, got " + describe(value));
      else if (schema.required && value.Scalar().empty()) problem(out, file, w, path, "must not be empty");
      return;
    case ValueType::vec3: {
      bool ok = value.IsSequence() && value.size() == 3;
      double v = 0;
      if (ok)
        for (std::size_t i = 0; i < 3; ++i)
          ok = ok && is_plain_scalar(value[i]) && parse_finite(value[i].Scalar(), v);
      if (!ok) problem(out, file, w, path, "expected a vector [x, y, z] of three numbers, got " + describe(value));
      return;
    }
    case ValueType::enumeration: {
      if (!value.IsScalar()) {
        problem(out, file, w, path, "expected one of " + join_quoted(schema.choices, " or ") + ", got " + describe(value));
        return;
      }
      const std::string s = value.Scalar();
      if (std::find(schema.choices.begin(), schema.choices.end(), s) != schema.choices.end()) return;
      std::string near = nearest_word(s, schema.choices);
      problem(out, file, w, path,
              "unknown value `" + s + "`" + (near.empty() ? "" : ", did you mean `" + near + "`?") +
                  " (one of " + join_quoted(schema.choices, ", ") + ")");
      return;
    }
    case ValueType::list: {
      if (!value.IsSequence()) {
        problem(out, file, w, path, "expected a list, got " + describe(value));
        return;
      }
      const std::size_t n = value.size();
      if (n < schema.min_items || (schema.max_items && n > schema.max_items))
        problem(out, file, w, path, "has " + std::to_string(n) + " items, expected " + count_text(schema));
      for (std::size_t i = 0; i < n; ++i) {
        const std::string p = path + "[" + std::to_string(i) + "]";
        YAML::Node item = value[i];
        if (item.IsNull()) problem(out, file, where(item).line ? where(item) : w, p, "empty list item");
        else validate_node(item, schema.item(), file, p, out);
      }
      return;
    }
    case ValueType::map:
      if (!value.IsMap()) {
        problem(out, file, w, path, "expected a map of `key: value` entries, got " + describe(value));
        return;
      }
      validate_map(value, schema, file, path, out);
      return;
  }
}

// ---- The case schema -----------------------------------------------------------------------------

namespace {

// Shared pieces
SchemaNode axis_key() { return vec3_key("axis", "rotation axis of the angles (world frame, need not be unit)").def("[0, 0, 1]"); }
SchemaNode interpolation_key() {
  return enum_key("interpolation", {"linear", "cubic"}, "between the points; `cubic`: C1 Hermite through them").def("linear");
}
SchemaNode pivot_key() {
  return vec3_key("pivot_m", "rotation centre: a point of the wall at rest, world frame (it travels with the translation)")
      .def("[0, 0, 0]");
}

SchemaNode motion_schema() {
  SchemaNode m = map_key("motion", "how the wall moves (a plain function of time; `fixed` when left out)",
                         {enum_key("kind", {"fixed", "waypoints", "stroke", "table", "oscillation", "expression", "servo", "servo_hold"},
                                   "motion profile")
                              .def("fixed")});
  m.variant_key = "kind";
  m.variant("fixed", "The wall stays where it was placed.", {});
  m.variant("waypoints",
            "Positions of the wall frame origin (world frame) and/or rotation angles about `axis` at given "
            "times (at least one of the two lists); before the first and after the last time the wall "
            "rests there.",
            {list_key("times_s", "times of the waypoints, strictly increasing", number_key("", "")).req().items(1),
             list_key("positions_m", "origin position at each time (as many as `times_s`); left out: the origin stays at [0, 0, 0] (a rotation only); give it, `angles_rad` or both", vec3_key("", "")),
             list_key("angles_rad", "rotation angle about `axis` at each time (as many as `times_s`); left out: no rotation", number_key("", "")),
             interpolation_key(), axis_key(), pivot_key()});
  m.variant("stroke",
            "The feed-shoe cycle: from `start_s` advance by `stroke_m` along `direction` at `speed_m_s`, "
            "rest there `dwell_s`, optionally oscillate `oscillations` times back by `oscillation_amplitude_m` "
            "and forward again at `speed_m_s`, then return to the start pose at `return_speed_m_s`. Read as "
            "linear `waypoints` at times [start_s, start_s + stroke_m/speed_m_s, + dwell_s, (+ "
            "oscillation_amplitude_m/speed_m_s per leg), + stroke_m/return_speed_m_s] and positions "
            "[0, d stroke_m, d stroke_m, ..., 0], d the unit direction. Plain numbers, so a sweep can vary them "
            "(`--set walls.N.motion.speed_m_s=...`).",
            {vec3_key("direction", "direction of the advance (world frame, need not be unit)").req(),
             number_key("stroke_m", "length of the advance").req().above(0),
             number_key("speed_m_s", "speed of the advance (and of the oscillations)").req().above(0),
             number_key("dwell_s", "rest at the end of the advance before the oscillations and the return").def("0").at_least(0),
             number_key("return_speed_m_s", "speed of the return; left out: `speed_m_s`").above(0),
             number_key("start_s", "time the advance starts (the wall rests at its start pose before), on the wall's motion clock").def("0").at_least(0),
             integer_key("oscillations", "back-and-forth strokes after the dwell").def("0").at_least(0).at_most(1000),
             number_key("oscillation_amplitude_m", "length of each oscillation leg (at most `stroke_m`)").def("0").at_least(0)});
  m.variant("table", "Waypoints from a CSV table with the header `t_s,x_m,y_m,z_m[,angle_rad]`.",
            {string_key("file", "CSV file, relative to the case file's folder").req(), interpolation_key(),
             axis_key(), pivot_key()});
  m.variant("oscillation", "position = amplitude_m * sin(2 pi frequency_Hz t + phase_rad) along `direction`.",
            {vec3_key("direction", "direction of the oscillation (world frame, need not be unit)").def("[1, 0, 0]"),
             number_key("amplitude_m", "amplitude").req().at_least(0),
             number_key("frequency_Hz", "frequency").req().above(0),
             number_key("phase_rad", "phase at t = 0").def("0")});
  m.variant("expression", "Free expressions (muparser syntax) of the time `t` in s.",
            {string_key("x_m", "x position of the origin").def("0"), string_key("y_m", "y position of the origin").def("0"),
             string_key("z_m", "z position of the origin").def("0"),
             string_key("angle_rad", "rotation angle about `axis`").def("0"), axis_key(), pivot_key()});
  m.variant("servo",
            "Move along `direction` at `speed_m_s` until the wall force (or mean pressure, with `_Pa` targets "
            "and the wall's `pressure_area_m2`) reaches the high target, back until it drops to the low "
            "target, for `cycles` cycles. The load is the force the granules put on the wall at the previous "
            "step along -`direction`. Optional approach: first advance at `approach_speed_m_s` until the "
            "load reaches `approach_until_N` (or `_Pa`); the cycles start from there. Any wall but a box "
            "can carry a servo (a plane, cylinder or mesh punch).",
            {vec3_key("direction", "direction of the loading stroke (world frame, need not be unit)").req(),
             number_key("speed_m_s", "punch speed").req().above(0),
             number_key("target_high_N", "force that ends a loading stroke").above(0),
             number_key("target_high_Pa", "mean pressure that ends a loading stroke").above(0),
             number_key("target_low_N", "force that ends an unloading stroke").at_least(0),
             number_key("target_low_Pa", "mean pressure that ends an unloading stroke").at_least(0),
             integer_key("cycles", "number of load-unload cycles").req().at_least(1).at_most(1e6),
             number_key("approach_speed_m_s", "speed of the approach before the cycles (needs `approach_until_N` or `_Pa`)").above(0),
             number_key("approach_until_N", "force that ends the approach (below the high target)").above(0),
             number_key("approach_until_Pa", "mean pressure that ends the approach (below the high target)").above(0)},
            {{{"target_high_N", "target_high_Pa"}, true}, {{"target_low_N", "target_low_Pa"}, true},
             {{"approach_until_N", "approach_until_Pa"}, false}});
  m.variant("servo_hold",
            "Hold the load on the wall at a target (a shear-cell lid at a constant normal stress): move along "
            "`direction` at v = max_speed_m_s * clamp((target - load) / (band_percent/100 * target), -1, 1), "
            "a proportional controller bounded by max_speed_m_s (LIGGGHTS `fix mesh/surface/stress/servo`, its "
            "proportional term). The load is the force the granules put on the wall at the previous step along "
            "-`direction` (mean pressure with `target_Pa` and the wall's `pressure_area_m2`). A stage's "
            "`servo_target_Pa` changes the target from its start on. Any wall but a box can carry it.",
            {vec3_key("direction", "direction of advance into the bed (world frame, need not be unit)").req(),
             number_key("max_speed_m_s", "largest speed of the wall").req().above(0),
             number_key("target_N", "force to hold").above(0),
             number_key("target_Pa", "mean pressure to hold (needs the wall's `pressure_area_m2`)").above(0),
             number_key("band_percent", "load error, in percent of the target, at which the speed reaches "
                                        "max_speed_m_s (the controller's gain: max_speed_m_s / (band x target))")
                 .def("10")
                 .above(0)},
            {{{"target_N", "target_Pa"}, true}});
  return m;
}

// A contact slot: its key, its choices (the engine's slot names) and the engine's default.
SchemaNode slot_key(ContactSlot s, std::string doc) {
  return enum_key(slot_name(s), slot_choice_names(s), std::move(doc)).def(slot_choice(ContactLawConfig{}, s));
}

SchemaNode build_case_schema() {
  // Materials and contact law
  SchemaNode materials = list_of_maps_key(
      "materials", "granule powders and wall surfaces",
      {string_key("name", "name used by pairs, sources and walls").req(),
       number_key("density_kg_m3", "apparent granule density (walls: unused)").def("1650").above(0),
       number_key("youngs_modulus_Pa", "Young's modulus for the Hertz normal law; 0: rigid (a wall), but not both materials of a pair").def("0").at_least(0),
       number_key("poisson_ratio", "Poisson's ratio (Hertz normal law)").def("0.25").at_least(0).below(0.5)});
  materials.items(1);
  materials.req();

  SchemaNode contact = map_key(
      "contact", "contact law: one model per slot (the keys below); per contact they are evaluated normal -> damping -> cohesion -> tangential -> rolling (src/engine/contact_model.h)",
      {slot_key(ContactSlot::normal, "normal force law"),
       slot_key(ContactSlot::tangential, "tangential force law"),
       slot_key(ContactSlot::rolling, "rolling resistance law"),
       slot_key(ContactSlot::cohesion, "cohesion law (`capillary`: pendular liquid bridge, acts up to its rupture distance)")});

  SchemaNode pairs = list_of_maps_key(
      "pairs",
      "contact parameters of material pairs (given once, in either order); every granule material "
      "needs a pair with itself, with the other granule materials and with every wall material",
      {list_key("materials", "the two material names", string_key("", "")).req().items(2, 2),
       number_key("kn_N_m", "normal stiffness of the linear law for the real granules (hysteretic: the loading stiffness k1); the simulation uses coarse_grain x this (`scale`)").def("400").above(0),
       number_key("k2_over_k1", "hysteretic normal law (Walton & Braun 1986, Luding 2008): unloading/reloading stiffness k2 over the loading stiffness k1 = `kn_N_m`, dimensionless, >= 1; unloading from the largest overlap delta_max leaves the plastic overlap (1 - k1/k2) delta_max, and a head-on collision without damping returns e = sqrt(k1/k2). Needed on every pair under `contact.normal: hysteretic`, refused under the other laws").at_least(1),
       number_key("kt_over_kn", "tangential / normal stiffness k_t / k_n (hertz: k_t / S_n, the tangent normal stiffness). Left out: 2/7 under the linear law; under hertz Mindlin's no-slip ratio 4 G*/E* from the pair's moduli and Poisson ratios, 2(1 - nu)/(2 - nu) for like materials (Mindlin 1949), 2/7 when neither material has a modulus").def("0.2857142857142857").at_least(0),
       number_key("restitution", "coefficient of restitution; sets the normal damping (hysteretic: the dashpot's part, damping ratio zeta on both branches; the collision returns restitution x sqrt(k1/k2))").above(0).at_most(1),
       number_key("damping_Ns_m", "viscous normal damping for the real granules (instead of `restitution`); the simulation uses coarse_grain^2 x this (`scale`)").at_least(0),
       bool_key("limit_damping", "clamp the normal force (spring + dashpot) at >= 0, as LAMMPS `limit_damping`; without it the dashpot pulls the granules together near the end of a damped contact, as in LAMMPS by default").def("false"),
       number_key("friction", "sliding friction coefficient").def("0.5").at_least(0),
       number_key("friction_angle_deg", "sliding friction angle (instead of `friction`)").at_least(0).below(90),
       number_key("rolling_friction", "rolling resistance coefficient").def("0").at_least(0),
       number_key("rolling_damping_ratio", "EPSD viscous rolling damping, fraction of critical").def("0").at_least(0),
       number_key("cohesion_energy_J_m3", "SJKR cohesion energy density").def("0").at_least(0),
       number_key("liquid_volume_m3", "capillary: liquid bridge volume").def("0").at_least(0),
       number_key("surface_tension_N_m", "capillary: liquid surface tension (water at 25 C: 0.072)").def("0").at_least(0),
       number_key("contact_angle_deg", "capillary: liquid-solid contact angle").at_least(0).below(90),
       number_key("contact_angle_rad", "capillary: contact angle (instead of `contact_angle_deg`)").at_least(0).below(1.5707963267948966)});
  pairs.item().one_of({"restitution", "damping_Ns_m"});
  pairs.item().at_most_one_of({"contact_angle_deg", "contact_angle_rad"});
  pairs.item().at_most_one_of({"friction", "friction_angle_deg"});

  SchemaNode sieve = map_key(
      "sieve",
      "granule size distribution: a cumulative sieve curve of mass passing vs opening (diameter); "
      "between two sieves the cumulative mass is linear in the diameter; mass below the first sieve "
      "(a first value above 0 %) is placed between half the first size and the first size; a single "
      "size makes all granules that size",
      {list_key("sizes_m", "sieve openings of the real powder, strictly increasing; simulated diameters are coarse_grain x these (`scale`)", number_key("", "").above(0)).req().items(1),
       list_key("passing_percent", "cumulative mass passing each sieve, increasing, ending at 100",
                number_key("", "").at_least(0).at_most(100))
           .req()
           .items(1)});
  sieve.req();

  // Sources
  SchemaNode sources = list_of_maps_key(
      "sources", "where and how granules enter",
      {string_key("name", "name used by `fill` stages").req(),
       enum_key("kind", {"random", "list"}, "granules at random places in a box with sizes from the sieve, or given one by one").def("random"),
       string_key("material", "granule material name (`list`: of the granules that name none)").req(),
       number_key("start_s", "insertion start, from the start of the fill stage").def("0").at_least(0)});
  sources.item().variant_key = "kind";
  sources.item().variant(
      "random", "Granules at random non-overlapping places in a box (or the cylinder inscribed in it), "
                "diameters drawn from the sieve curve, inserted in batches until the count or mass is in.",
      {vec3_key("lo_m", "low corner of the insertion box (world frame)").req(),
       vec3_key("hi_m", "high corner of the insertion box (world frame)").req(),
       enum_key("shape", {"box", "cylinder"},
                "insertion region: the box, or the vertical cylinder inscribed in it (axis along z through the box "
                "centre, radius half the smaller horizontal side; e.g. a die bore)")
           .def("box"),
       integer_key("count", "number of real granules to insert; the simulation inserts count / coarse_grain^3 (rounded, at least 1)").at_least(1),
       number_key("mass_kg", "total granule mass to insert (instead of `count`)").above(0),
       number_key("packing_fraction", "largest solid fraction of the box (random placement)").def("0.3").above(0).at_most(0.74),
       vec3_key("velocity_m_s", "initial granule velocity").def("[0, 0, 0]"),
       bool_key("allow_empty", "true: a fill stage in which this source inserts no granule goes on (false: the run "
                               "stops with an error naming the source, e.g. a granule larger than the box)")
           .def("false"),
       integer_key("seed", "random seed of this source (default: derived from the case `seed` and the source's index)").at_least(0),
       string_key("follows", "name of a wall the box moves with (a hopper that keeps a moving feed shoe full): `lo_m`, "
                             "`hi_m` are given at the wall's placed pose, the box follows its translation, and the granules "
                             "start with the wall's velocity added; each batch fills what room the box has (up to "
                             "`packing_fraction`) while a `fill` stage names the source; the wall must not rotate")},
      {{{"count", "mass_kg"}, true}});
  SchemaNode granules = list_of_maps_key(
      "granules", "the granules",
      {vec3_key("position_m", "centre (world frame)").req(),
       number_key("radius_m", "radius").above(0),
       number_key("diameter_m", "diameter (instead of `radius_m`)").above(0),
       vec3_key("velocity_m_s", "velocity").def("[0, 0, 0]"),
       vec3_key("angular_velocity_rad_s", "angular velocity (world frame)").def("[0, 0, 0]"),
       string_key("material", "material name (default: the source's)")});
  granules.item().one_of({"radius_m", "diameter_m"});
  granules.items(1);
  sources.item().variant(
      "list",
      "Granules given one by one, as LAMMPS `create_atoms single` or a data file would: each its centre, size, "
      "velocity, spin and material, inserted all at once at `start_s` (an impact test, a bed packed by another "
      "code). Inline (`granules`) or from a CSV file (`file`) whose header names the columns with their units: "
      "`x_m,y_m,z_m` and `radius_m` or `diameter_m` are needed; `vx_m_s,vy_m_s,vz_m_s`, "
      "`wx_rad_s,wy_rad_s,wz_rad_s` and `material` may follow, in any order; `#` starts a comment line. "
      "Overlapping granules, granules outside the domain and granules overlapping a wall are refused with "
      "their file:line. The sizes are the simulated ones: a list is not coarse-grained (`scale.coarse_grain` must "
      "be 1), and the sieve still sets the default voxel and skin.",
      {granules,
       string_key("file", "CSV file of granules, relative to the case file's folder")},
      {{{"granules", "file"}, true}});

  // Walls
  SchemaNode wall = map_key(
      "", "",
      {string_key("name", "name used by `move` and `compress` stages and in outputs").req(),
       enum_key("kind", {"plane", "box", "cylinder", "mesh"}, "wall geometry").req(),
       string_key("material", "wall material name").req(),
       number_key("pressure_area_m2", "area for the reported mean pressure (punch face); 0: none").def("0").at_least(0),
       motion_schema()});
  wall.variant_key = "kind";
  wall.variant("plane", "An infinite plane; granules live on the side the normal points to.",
               {vec3_key("point_m", "a point of the plane (world frame at t = 0)").req(),
                vec3_key("normal", "normal towards the granules (need not be unit)").req()});
  wall.variant("box", "The inside of an axis-aligned box (six planes); granules live inside.",
               {vec3_key("lo_m", "low corner").req(), vec3_key("hi_m", "high corner").req(),
                bool_key("open_top", "leave out the +z face").def("false")});
  wall.variant("cylinder",
               "The inside of a circular cylinder, infinite along its axis (a die bore); granules live inside. "
               "A closed container (a drum with ends) is a mesh with `shell: true`.",
               {vec3_key("center_m", "a point of the axis (world frame at t = 0)").req(),
                vec3_key("axis", "axis direction (need not be unit)").def("[0, 0, 1]"),
                number_key("radius_m", "inner radius").req().above(0)});
  wall.variant("mesh", "A triangle mesh (STL/OBJ/PLY) turned into a distance field.",
               {string_key("file", "mesh file, relative to the case file's folder").req(),
                number_key("scale", "factor on the mesh coordinates (0.001 for a mesh in mm)").def("1").above(0),
                vec3_key("translation_m", "translation applied after scaling and rotation").def("[0, 0, 0]"),
                vec3_key("rotation_axis", "axis of the placement rotation").def("[0, 0, 1]"),
                number_key("rotation_deg", "placement rotation angle about `rotation_axis`").def("0"),
                bool_key("shell", "a plate of `shell_thickness_m` around the surface, granules on both sides, instead of a closed solid with granules outside it: an open surface needs it, and so does a closed container meant to hold granules inside (a drum with its ends, a lidded box; docs/walls.md)").def("false"),
                number_key("shell_thickness_m", "shell thickness (needed when `shell: true`)").def("0").at_least(0),
                number_key("voxel_m", "distance-field voxel size, at most the smallest granule radius (simulated); 0: a quarter of that radius").def("0").at_least(0)});
  SchemaNode walls = list_key("walls", "walls: analytic planes, boxes and cylinders, meshes", wall);

  // Stages: the common keys here, each kind's own keys from its plug-in (stage_kinds())
  std::vector<std::string> stage_kind_names;
  for (const StageKind& k : stage_kinds()) stage_kind_names.push_back(k.name);
  SchemaNode stage = map_key(
      "", "",
      {string_key("name", "stage name, in outputs").req(),
       enum_key("kind", stage_kind_names, "what the stage does").req(),
       number_key("duration_s", "run for this long").at_least(0),
       number_key("max_duration_s", "upper bound when the stage ends on a stop criterion").at_least(0),
       number_key("min_duration_s", "the stop criterion is not judged before this (at most `max_duration_s`), e.g. "
                                    "after a stiffness switch, while the overlaps release their energy").def("0").at_least(0),
       number_key("ke_per_granule_J", "stop when the mean kinetic energy per real granule drops below this (x coarse_grain^3 per simulated granule)").def("0").at_least(0),
       list_key("walls", "names of the walls that follow their motion during this stage (the others stay where they are)",
                string_key("", "")),
       number_key("kn_N_m", "normal stiffness of every contact pair during this stage (linear law, or k1 of the hysteretic law; real-granule value, "
                            "x coarse_grain in the simulation; the time step follows it; afterwards each pair's own "
                            "`kn_N_m` returns), e.g. to pour a bed softly")
           .above(0),
       number_key("servo_target_Pa", "new load target of every `servo_hold` wall the stage names (needs the "
                                     "wall's `pressure_area_m2`), from the stage's start on; it stays after the "
                                     "stage (e.g. the normal stress of a shear-cell step)")
           .above(0)});
  stage.at_most_one_of({"duration_s", "max_duration_s"});
  stage.variant_key = "kind";
  for (const StageKind& k : stage_kinds()) stage.variant(k.name, k.doc, k.fields());
  SchemaNode stages = list_key("stages", "the run, stage after stage", stage);
  stages.req().items(1);

  // Observers: the outputs beyond the standard ones of `output`, each kind's keys from its plug-in
  std::vector<std::string> observer_kind_names;
  for (const ObserverKind& k : observer_kinds()) observer_kind_names.push_back(k.name);
  SchemaNode observer = map_key(
      "", "",
      {enum_key("kind", observer_kind_names, "what the observer writes").req(),
       number_key("every_s", "interval in simulated time; 0: the kind's default").def("0").at_least(0),
       integer_key("every_steps", "interval in time steps (instead of `every_s`); 0: none").def("0").at_least(0),
       bool_key("enabled", "false: leave this (standard) observer out of the run").def("true")});
  observer.at_most_one_of({"every_s", "every_steps"});
  observer.variant_key = "kind";
  for (const ObserverKind& k : observer_kinds()) observer.variant(k.name, k.doc, k.fields());
  SchemaNode observers = list_key(
      "observers",
      "outputs of the run besides the standard ones that `output` sets (timeseries, vtk, checkpoint, summary, plots, "
      "wall_forces, section_picture); an entry of a standard kind replaces it (with its own interval, or "
      "`enabled: false` to leave it out)",
      observer);

  // Run control
  SchemaNode output = map_key(
      "output", "what is written, how often",
      {string_key("dir", "output folder (relative to the working directory)").def("out"),
       number_key("vtk_every_s", "VTK frame interval in simulated time; 0: at stage ends only").def("0").at_least(0),
       number_key("csv_every_s", "CSV row interval in simulated time; 0: every 1000 steps").def("0").at_least(0),
       number_key("checkpoint_every_s", "checkpoint interval in simulated time; 0: none").def("0").at_least(0)});
  SchemaNode time_step = map_key(
      "time_step", "time step: a fraction of the critical time, or explicit",
      {number_key("safety", "dt = safety * critical time pi sqrt(m_eff / k) of the stiffest spring (tangential and rolling springs included) and the lightest granules (summary.json `critical_time_s`; not a contact time: `contact_time_s.<a>-<b>`)").def("0.05").above(0).at_most(1),
       number_key("dt_s", "explicit time step (refused above the stability limit)").above(0),
       number_key("hertz_impact_speed_m_s", "impact speed used to estimate the Hertz contact time").def("1").above(0)});
  SchemaNode neighbour = map_key(
      "neighbour", "neighbour search",
      {number_key("skin_m", "Verlet skin (default 0.1 x the smallest diameter)").above(0),
       integer_key("sort_every", "spatially sort granules every N list rebuilds; 0: never").def("1").at_least(0).at_most(2147483647)});
  SchemaNode scale = map_key(
      "scale", "coarse-graining: the case holds real-granule values, the simulation runs granules "
               "coarse_grain times larger with the contact parameters of the scale law (src/app/scale.h)",
      {number_key("coarse_grain", "alpha = simulated / real diameter: sizes x alpha, linear k_n x alpha, "
                                  "damping_Ns_m x alpha^2, surface_tension_N_m x alpha, liquid_volume_m3 x alpha^3, granule counts / alpha^3, "
                                  "ke_per_granule_J x alpha^3, air drag on a granule x alpha^3 of a real granule's (at d / alpha); Young's modulus, cohesion energy density, friction, restitution and the gas unchanged")
           .def("1")
           .at_least(1)
           .at_most(100)});
  SchemaNode air = map_key(
      "air", "the gas around the granules: drag and buoyancy on every granule, a body force applied with gravity "
             "(one-way: the gas is at rest or moves uniformly; src/engine/fluid.h, docs/extending.md)",
      {enum_key("drag", drag_law_names(),
                "drag law: `none` (vacuum: no drag, no buoyancy), `stokes` F = 3 pi mu d (u - v) (Stokes 1851), "
                "`schiller_naumann` the same x (1 + 0.15 Re^0.687), Re = rho_f |u - v| d / mu < 1000, Newton's "
                "C_D = 0.44 above (Schiller & Naumann 1933); with either, buoyancy -rho_f V g. No voidage "
                "correction (Di Felice 1994): drag in a dense stream is underestimated. Coarse-grained: the drag on a "
                "simulated granule is coarse_grain^3 times that on a real granule at the same slip (`scale`)")
           .def("none"),
       number_key("viscosity_Pa_s", "dynamic viscosity mu of the gas (air at 20 C: 1.81e-5)").def("1.81e-5").above(0).at_most(10),
       number_key("density_kg_m3", "density rho_f of the gas (air at 20 C: 1.20)").def("1.2").at_least(0).below(1e4),
       vec3_key("velocity_m_s", "velocity u of the gas, uniform in space and time").def("[0, 0, 0]"),
       number_key("drag_correction", "dimensionless factor C on the drag, for what the isolated-sphere law leaves "
                                     "out (a non-spherical shape; the voidage of a dense stream); 1: a sphere alone")
           .def("1")
           .above(0)
           .at_most(100)});
  SchemaNode domain = map_key("domain", "granules leaving this box are removed",
                              {vec3_key("lo_m", "low corner").def("[-1, -1, -1]"),
                               vec3_key("hi_m", "high corner").def("[1, 1, 1]")});

  return map_key("", "",
                 {string_key("description", "free text about the case (not used by the run)"), materials, contact,
                  pairs, sieve, scale, sources, walls, stages, output, observers, time_step, neighbour,
                  vec3_key("gravity_m_s2", "gravitational acceleration").def("[0, 0, -9.81]"), air, domain,
                  integer_key("seed", "random seed of the run").def("1").at_least(0)});
}

}  // namespace

const SchemaNode& case_schema() {
  static const SchemaNode schema = build_case_schema();
  return schema;
}

// ---- Markdown reference --------------------------------------------------------------------------

namespace {

std::string md_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    if (c == '|') r += "\\|";
    else r += c;
  }
  return r;
}

std::string unit_column(const SchemaNode& f) {
  if (!f.unit.empty()) return f.unit;
  std::string u = unit_of_key(f.key);
  if (!u.empty()) return u;
  if (f.type == ValueType::list) return unit_column(f.item());
  return "";
}

std::string range_column(const SchemaNode& f) {
  std::vector<std::string> parts;
  if (f.type == ValueType::enumeration) {
    std::string s;
    for (const std::string& c : f.choices) s += (s.empty() ? "" : " \\| ") + ("`" + c + "`");
    parts.push_back(s);
  }
  if (!range_text(f).empty()) parts.push_back(range_text(f));
  if (f.type == ValueType::list) {
    if (!count_text(f).empty()) parts.push_back(count_text(f));
    std::string ir = range_text(f.item());
    if (!ir.empty()) parts.push_back("each " + ir);
  }
  std::string s;
  for (const std::string& p : parts) s += (s.empty() ? "" : "; ") + p;
  return s;
}

void md_table(std::ostringstream& md, const std::vector<SchemaNode>& fields) {
  md << "| key | type | unit | default | range | description |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const SchemaNode& f : fields) {
    std::string def = !f.default_yaml.empty() ? "`" + f.default_yaml + "`" : (f.required ? "**required**" : "—");
    md << "| `" << f.key << "` | " << type_name(f) << " | " << md_escape(unit_column(f)) << " | " << def << " | "
       << range_column(f) << " | " << md_escape(f.doc) << " |\n";
  }
  md << "\n";
}

void md_groups(std::ostringstream& md, const std::vector<KeyGroup>& groups) {
  for (const KeyGroup& g : groups)
    md << "- " << (g.exactly_one ? "Exactly one of " : "At most one of ") << join_quoted(g.keys, " and ") << ".\n";
  if (!groups.empty()) md << "\n";
}

// The map or list-of-maps section of a field at `path`; recurses into nested maps.
void md_sections(std::ostringstream& md, const SchemaNode& map, const std::string& path, const std::string& doc);

void md_children(std::ostringstream& md, const std::vector<SchemaNode>& fields, const std::string& path) {
  for (const SchemaNode& f : fields) {
    std::string p = path.empty() ? f.key : path + "." + f.key;
    if (f.type == ValueType::map) md_sections(md, f, p, f.doc);
    else if (f.type == ValueType::list && f.item().type == ValueType::map) md_sections(md, f.item(), p + "[]", f.doc);
  }
}

void md_sections(std::ostringstream& md, const SchemaNode& map, const std::string& path, const std::string& doc) {
  md << "## " << (path.empty() ? "Top level" : "`" + path + "`") << "\n\n";
  if (!doc.empty()) md << (!path.empty() && path.back() == ']' ? "Each item: " : "") << doc << ".\n\n";
  if (!map.fields.empty()) md_table(md, map.fields);
  md_groups(md, map.groups);
  for (const SchemaVariant& v : map.variants) {
    md << "### `" << (path.empty() ? "" : path + " ") << map.variant_key << ": " << v.value << "`\n\n";
    md << v.doc << "\n\n";
    if (!v.fields.empty()) md_table(md, v.fields);
    md_groups(md, v.groups);
  }
  md_children(md, map.fields, path);
  for (const SchemaVariant& v : map.variants) md_children(md, v.fields, path);
}

}  // namespace

const std::string& schema_example_yaml() {
  static const std::string text =
      "# Pour granules into an open steel box, then let them settle.\n"
      "materials:\n"
      "  - {name: granule, density_kg_m3: 1650}\n"
      "  - {name: steel}\n"
      "pairs:\n"
      "  - {materials: [granule, granule], kn_N_m: 400, restitution: 0.5, friction: 0.5}\n"
      "  - {materials: [granule, steel], kn_N_m: 400, restitution: 0.6, friction_angle_deg: 20}\n"
      "sieve:                                   # diameters, cumulative mass passing\n"
      "  sizes_m: [0.0002, 0.0004, 0.0005]\n"
      "  passing_percent: [0, 60, 100]\n"
      "sources:\n"
      "  - name: curtain\n"
      "    material: granule\n"
      "    lo_m: [0.001, 0.001, 0.012]\n"
      "    hi_m: [0.009, 0.009, 0.020]\n"
      "    count: 2000\n"
      "walls:\n"
      "  - {name: box, kind: box, material: steel, lo_m: [0, 0, 0], hi_m: [0.01, 0.01, 0.03], open_top: true}\n"
      "stages:\n"
      "  - {name: pour, kind: fill, sources: [curtain], duration_s: 0.1}\n"
      "  - {name: settle, kind: settle, ke_per_granule_J: 1.0e-12, max_duration_s: 0.5}\n"
      "output: {dir: out/pour, vtk_every_s: 0.01}\n"
      "domain: {lo_m: [-0.005, -0.005, -0.005], hi_m: [0.015, 0.015, 0.035]}\n";
  return text;
}

std::string schema_markdown() {
  std::ostringstream md;
  md << "# Case file reference\n\n"
     << "<!-- Generated by tiledem::schema_markdown() in src/app/schema.cpp; do not edit by hand. A test\n"
     << "     (tests/app/test_schema.cpp) fails when this file differs from the generated text; regenerate\n"
     << "     with: TILEDEM_UPDATE_DOCS=1 build/tests/test_app \"[docs]\" -->\n\n"
     << "A case file is a YAML map. Every key below is checked before anything runs: an unknown key, a\n"
     << "wrong type, a missing required key or a value out of range stops the run with\n"
     << "`file:line:col: key.path: message` for each problem (unknown keys come with the nearest valid\n"
     << "key). List indices in key paths count from 0. File paths (meshes, tables) are relative to the\n"
     << "folder of the case file. Example (more in `cases/examples/`):\n\n"
     << "```yaml\n" << schema_example_yaml() << "```\n\n"
     << "All values are SI. A key that has a unit carries it as a suffix:\n\n"
     << "| suffix | unit |\n|---|---|\n";
  for (const auto& [suffix, unit] : unit_suffixes()) md << "| `" << suffix << "` | " << unit << " |\n";
  md << "\nTypes: `vec3` is a list of three numbers `[x, y, z]` (world frame); `enum` is one of the listed\n"
     << "words. A `###` section lists the keys a map takes only for one value of its `kind`.\n\n";
  md_sections(md, case_schema(), "", "");
  std::string s = md.str();
  while (s.size() > 1 && s[s.size() - 1] == '\n' && s[s.size() - 2] == '\n') s.pop_back();
  return s;
}

}  // namespace tiledem
