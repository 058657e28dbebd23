// The case-file schema: a declarative description of every key a case file may hold (type, unit,
// range, default, one-line doc, nested maps and lists of maps, maps whose keys depend on a `kind`),
// the generic validator that checks a parsed YAML tree against it, and the Markdown reference
// generated from it (docs/case-file.md), so that the documentation cannot drift from the parser.
//
// Unit convention: a key that has a unit carries it as a suffix (`_m`, `_s`, `_kg_m3`, ...), see
// unit_of_key(). All values are SI.
#pragma once
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace tiledem {

// ---- Problems and the error that carries them -----------------------------------------------------

// One problem found in a case file. line and column are 1-based (0: unknown).
struct CaseProblem {
  std::string file;     // case file name as given to the loader
  int line = 0, column = 0;
  std::string path;     // key path, e.g. `walls[2].motion.amplitude_m` (list indices 0-based)
  std::string message;  // what is wrong, with the nearest valid key where there is one

  // "file:line:col: path: message" (the location parts that are unknown are left out).
  std::string text() const;
};

// Thrown by the case loader with every problem it found, one per line in what().
class CaseError : public std::runtime_error {
 public:
  explicit CaseError(std::vector<CaseProblem> problems);
  const std::vector<CaseProblem>& problems() const { return problems_; }

 private:
  std::vector<CaseProblem> problems_;
};

// ---- The schema ----------------------------------------------------------------------------------

enum class ValueType { number, integer, boolean, string, vec3, enumeration, list, map };

struct SchemaNode;

// A set of alternative keys in one map: `exactly_one` of them must be present, or at most one.
struct KeyGroup {
  std::vector<std::string> keys;
  bool exactly_one = false;
};

// Keys that a map takes only when its variant key (e.g. `kind`) has the value `value`.
struct SchemaVariant {
  std::string value;
  std::string doc;
  std::vector<SchemaNode> fields;
  std::vector<KeyGroup> groups;  // alternative keys among this variant's fields
};

// One key of the case file (or a list item, or the root map).
struct SchemaNode {
  std::string key;               // the map key; empty for a list item and for the root
  ValueType type = ValueType::string;
  std::string doc;               // one line
  std::string unit;              // empty: derived from the key suffix (unit_of_key)
  bool required = false;
  std::string default_yaml;      // YAML text of the default; empty: none (absent means "not set")
  std::optional<double> min, max;  // number/integer range; min_open/max_open: strict bounds
  bool min_open = false, max_open = false;
  std::vector<std::string> choices;  // enumeration values
  std::size_t min_items = 0, max_items = 0;  // list length bounds (max 0: unbounded)
  std::vector<SchemaNode> fields;    // map: its keys; list: exactly one entry, the item schema
  std::string variant_key;           // map: the enumeration key that selects a variant
  std::vector<SchemaVariant> variants;
  std::vector<KeyGroup> groups;      // map: alternative keys

  // Fluent setters for building the schema.
  SchemaNode& req() { required = true; return *this; }
  SchemaNode& def(std::string yaml) { default_yaml = std::move(yaml); return *this; }
  SchemaNode& at_least(double v) { min = v; min_open = false; return *this; }
  SchemaNode& above(double v) { min = v; min_open = true; return *this; }
  SchemaNode& at_most(double v) { max = v; max_open = false; return *this; }
  SchemaNode& below(double v) { max = v; max_open = true; return *this; }
  SchemaNode& items(std::size_t lo, std::size_t hi = 0) { min_items = lo; max_items = hi; return *this; }
  SchemaNode& in_unit(std::string u) { unit = std::move(u); return *this; }
  SchemaNode& one_of(std::vector<std::string> keys) { groups.push_back({std::move(keys), true}); return *this; }
  SchemaNode& at_most_one_of(std::vector<std::string> keys) { groups.push_back({std::move(keys), false}); return *this; }
  SchemaNode& variant(std::string value, std::string vdoc, std::vector<SchemaNode> vfields,
                      std::vector<KeyGroup> vgroups = {}) {
    variants.push_back({std::move(value), std::move(vdoc), std::move(vfields), std::move(vgroups)});
    return *this;
  }

  // The field `name` of this map: a common field, or one of the variant `variant_value` (may be
  // empty: common fields only). Null when there is none.
  const SchemaNode* field(const std::string& name, const std::string& variant_value = "") const;
  // The variant with this value, or null.
  const SchemaVariant* find_variant(const std::string& value) const;
  // The item schema of a list.
  const SchemaNode& item() const { return fields.at(0); }
  SchemaNode& item() { return fields.at(0); }
};

// Node builders (the key carries the unit suffix where the value has a unit).
SchemaNode number_key(std::string key, std::string doc);
SchemaNode integer_key(std::string key, std::string doc);
SchemaNode bool_key(std::string key, std::string doc);
SchemaNode string_key(std::string key, std::string doc);
SchemaNode vec3_key(std::string key, std::string doc);
SchemaNode enum_key(std::string key, std::vector<std::string> choices, std::string doc);
SchemaNode map_key(std::string key, std::string doc, std::vector<SchemaNode> fields);
// A list whose items follow `item` (its key is ignored).
SchemaNode list_key(std::string key, std::string doc, SchemaNode item);
// A list of maps with these fields.
SchemaNode list_of_maps_key(std::string key, std::string doc, std::vector<SchemaNode> fields);

// The schema of a tiledem case file (the root map). Built once, thread-safe to read.
const SchemaNode& case_schema();

// ---- Validation ----------------------------------------------------------------------------------

// Check `value` against `schema`: types, ranges, list lengths, enumeration values, unknown keys
// (with the nearest valid key), missing required keys, duplicate keys, alternative key groups and
// variant keys. Appends one CaseProblem per defect to `out`; `file` is used for messages and
// `path` is the key path of `value` ("" for the root).
void validate_node(const YAML::Node& value, const SchemaNode& schema, const std::string& file,
                   const std::string& path, std::vector<CaseProblem>& out);

// ---- Helpers shared with the parser, the plots and the docs ---------------------------------------

// Optimal-string-alignment Damerau-Levenshtein distance (insert, delete, substitute, swap two
// neighbours), case-sensitive.
std::size_t edit_distance(const std::string& a, const std::string& b);

// The candidate nearest `word`, or "" when none is near enough: distance <= 2 or <= a third of the
// word's length; also a candidate that differs only by the unit suffix (`density` ->
// `density_kg_m3`, `amplitude_mm` -> `amplitude_m`), or one that starts the word or is started by it
// (`hertzian` -> `hertz`). "" as well when `word` is itself a candidate.
std::string nearest_word(const std::string& word, const std::vector<std::string>& candidates);

// The SI unit of a key from its suffix, e.g. "kn_N_m" -> "N/m", "gravity_m_s2" -> "m/s^2",
// "passing_percent" -> "%"; "" when the key has no unit suffix.
std::string unit_of_key(const std::string& key);

// The key without its unit suffix: "kinetic_energy_J" -> "kinetic_energy".
std::string strip_unit_suffix(const std::string& key);

// Parse a whole number text as YAML writes floats ("1.5", "-2e-3", "+4", ".5"), independent of the
// C locale; false unless all of `text` is one number. Accepts "nan" and "inf" (callers that need a
// finite value check it).
bool parse_number(const std::string& text, double& value);

// The unit suffixes in use, with their meaning ("_N_m" -> "N/m"), longest first.
const std::vector<std::pair<std::string, std::string>>& unit_suffixes();

// The Markdown reference of every key of the case file (docs/case-file.md is this text).
std::string schema_markdown();

// The short example case shown at the top of the reference (a test loads it, so it stays valid).
const std::string& schema_example_yaml();

// Name of a value type as written in messages and docs ("number", "list of vec3", ...).
std::string type_name(const SchemaNode& node);

}  // namespace tiledem
