#include "overrides.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cstring>

#include "binary_io.h"

namespace tiledem {

namespace {

CaseProblem set_problem(const std::string& arg, const std::string& path, std::string message) {
  return {"--set " + arg, 0, 0, path, std::move(message)};
}

bool is_index(const std::string& s) {
  return !s.empty() && s.size() <= 9 && std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit((unsigned char)c); });
}

std::string join_keys(const std::vector<std::string>& keys, std::size_t n) {
  std::string p;
  for (std::size_t i = 0; i < n; ++i)
    p += (is_index(keys[i]) || keys[i] == "*") && i ? "[" + keys[i] + "]" : (i ? "." : "") + keys[i];
  return p;
}

// "a number", "an enum", "a list of maps"
std::string a_type(const SchemaNode& s) {
  const std::string t = type_name(s);
  return (std::string("aeiou").find(t[0]) != std::string::npos ? "an " : "a ") + t;
}

// Every key a map may take: its common fields and those of all its variants (which variant applies is
// checked by the schema check once the value is in place, with its usual message).
std::vector<std::string> map_keys(const SchemaNode& map) {
  std::vector<std::string> keys;
  for (const SchemaNode& f : map.fields) keys.push_back(f.key);
  for (const SchemaVariant& v : map.variants)
    for (const SchemaNode& f : v.fields)
      if (std::find(keys.begin(), keys.end(), f.key) == keys.end()) keys.push_back(f.key);
  return keys;
}

const SchemaNode* any_field(const SchemaNode& map, const std::string& key) {
  if (const SchemaNode* f = map.field(key)) return f;
  for (const SchemaVariant& v : map.variants)
    for (const SchemaNode& f : v.fields)
      if (f.key == key) return &f;
  return nullptr;
}

// The value of `key` in a YAML map, by scalar key (undefined when absent).
YAML::Node find_key(const YAML::Node& map, const std::string& key) {
  for (auto it = map.begin(); it != map.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == key) return it->second;
  return YAML::Node(YAML::NodeType::Undefined);
}

// Apply one override; false (with a problem) when its key path or value is refused.
// `wild`: the override came from a `*` (a removal then leaves an item without the key alone).
bool apply_one(YAML::Node& root, const Override& o, const SchemaNode& schema, std::vector<CaseProblem>& out,
               bool wild = false) {
  YAML::Node value;
  if (!o.remove) try {
      value = YAML::Load(o.value);
    } catch (const YAML::Exception& e) {
      out.push_back(set_problem(o.arg, o.path(), "the value is not valid YAML: " + e.msg));
      return false;
    }

  // Walk the schema and the tree together; `node` is the parent of keys[i]
  const SchemaNode* s = &schema;
  YAML::Node node = root;
  for (std::size_t i = 0; i < o.keys.size(); ++i) {
    const std::string& k = o.keys[i];
    const bool last = i + 1 == o.keys.size();
    const std::string here = join_keys(o.keys, i), path = join_keys(o.keys, i + 1);
    const std::string where = here.empty() ? "at the top level" : "in `" + here + "`";
    if (s->type == ValueType::map) {
      const SchemaNode* f = any_field(*s, k);
      if (!f) {
        const std::vector<std::string> valid = map_keys(*s);
        std::string near = nearest_word(k, valid), msg = "unknown key `" + k + "` " + where;
        if (!near.empty()) msg += ", did you mean `" + near + "`?";
        else if (is_index(k)) msg += " (it is a map, not a list)";
        else {
          msg += "; valid keys here:";
          for (std::size_t j = 0; j < valid.size(); ++j) msg += (j ? ", `" : " `") + valid[j] + "`";
        }
        out.push_back(set_problem(o.arg, path, msg));
        return false;
      }
      if (!node.IsMap()) {
        out.push_back(set_problem(o.arg, here, (here.empty() ? "the case file is not a map" : "is not a map in the case file") +
                                                   std::string(", so it has no key `") + k + "`"));
        return false;
      }
      if (!last && f->type != ValueType::map && f->type != ValueType::list && f->type != ValueType::vec3) {
        out.push_back(set_problem(o.arg, join_keys(o.keys, i + 2), "`" + path + "` is " + a_type(*f) + ": the key path ends there"));
        return false;
      }
      YAML::Node child = find_key(node, k);
      if (last && o.remove) {
        if (child.IsDefined()) node.remove(k);
        else if (!wild) {
          out.push_back(set_problem(o.arg, path, "`" + path + "` is not in the case file: there is nothing to remove"));
          return false;
        }
        return true;
      }
      if (last) {
        node[k] = value;  // an existing key keeps its place in the map
        return true;
      }
      if (o.remove && (!child.IsDefined() || child.IsNull())) {
        if (wild) return true;
        out.push_back(set_problem(o.arg, path, "`" + path + "` is not in the case file: there is nothing to remove under it"));
        return false;
      }
      if (!child.IsDefined() || child.IsNull()) {
        // A map left out of the file (or a list: items must exist, see below)
        if (f->type != ValueType::map) {
          out.push_back(set_problem(o.arg, path, "`" + path + "` is not in the case file: set the whole " +
                                                     type_name(*f) + " (`--set " + path + "=[...]`)"));
          return false;
        }
        node[k] = YAML::Node(YAML::NodeType::Map);
        child.reset(find_key(node, k));
      }
      s = f;
      node.reset(child);  // rebinds (plain assignment would overwrite the parent's value)
    } else if (s->type == ValueType::list || s->type == ValueType::vec3) {
      if (!is_index(k)) {
        out.push_back(set_problem(o.arg, path, "`" + here + "` is " + a_type(*s) +
                                                   ": the next part of the key path must be an index 0, 1, ..., not `" + k + "`"));
        return false;
      }
      const std::size_t idx = std::stoul(k), n = node.IsSequence() ? node.size() : 0;
      if (!node.IsSequence() || idx >= n) {
        out.push_back(set_problem(o.arg, path, "index " + k + " is past the end of `" + here + "` (" +
                                                   std::to_string(n) + (n == 1 ? " item" : " items") + " in the case file)"));
        return false;
      }
      if (last && o.remove) {
        out.push_back(set_problem(o.arg, path, "a removal names a map key (`~stages.0.kn_N_m`), not a list item: set "
                                                   "the whole list instead (`--set " + here + "=[...]`)"));
        return false;
      }
      if (last) {
        node[idx] = value;
        return true;
      }
      if (s->type == ValueType::vec3) {
        out.push_back(set_problem(o.arg, path, "`" + path + "` is a number: the key path ends here"));
        return false;
      }
      s = &s->item();
      YAML::Node item = node[idx];
      node.reset(item);
    } else {
      out.push_back(set_problem(o.arg, path, "`" + here + "` is " + a_type(*s) + ": the key path ends there"));
      return false;
    }
  }
  return true;
}

// `path` is `prefix` or lies under it; a `[*]` in the prefix matches any index.
bool under(const std::string& path, const std::string& prefix) {
  std::size_t i = 0, j = 0;
  while (j < prefix.size()) {
    if (prefix.compare(j, 3, "[*]") == 0) {
      if (i >= path.size() || path[i] != '[') return false;
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos || !is_index(path.substr(i + 1, close - i - 1))) return false;
      i = close + 1, j += 3;
    } else {
      if (i >= path.size() || path[i] != prefix[j]) return false;
      ++i, ++j;
    }
  }
  return i == path.size() || path[i] == '.' || path[i] == '[';
}

// The override with every `*` part replaced by each index of the list there (in the tree as it is now):
// `pairs.*.kn_N_m` -> `pairs.0.kn_N_m`, `pairs.1.kn_N_m`. False (with a problem) when a `*` does not
// stand for the items of a list in the file.
bool expand_wildcards(const YAML::Node& root, const Override& o, std::vector<Override>& out,
                      std::vector<CaseProblem>& problems) {
  std::vector<std::vector<std::string>> paths{{}};
  std::vector<YAML::Node> nodes{root};
  for (std::size_t i = 0; i < o.keys.size(); ++i) {
    std::vector<std::vector<std::string>> next_paths;
    std::vector<YAML::Node> next_nodes;
    for (std::size_t p = 0; p < paths.size(); ++p) {
      const YAML::Node& n = nodes[p];
      auto step = [&](const std::string& k, const YAML::Node& child) {
        next_paths.push_back(paths[p]);
        next_paths.back().push_back(k);
        next_nodes.push_back(child);
      };
      if (o.keys[i] != "*") {
        YAML::Node child(YAML::NodeType::Undefined);
        if (n.IsMap()) child.reset(find_key(n, o.keys[i]));
        else if (n.IsSequence() && is_index(o.keys[i]) && std::stoul(o.keys[i]) < n.size()) child.reset(n[std::stoul(o.keys[i])]);
        step(o.keys[i], child);
        continue;
      }
      const std::string here = join_keys(paths[p], paths[p].size());
      if (!n.IsSequence() || n.size() == 0) {
        problems.push_back(set_problem(o.arg, here, "`*` stands for every item of a list, but `" + here + "` is " +
                                                        (n.IsSequence() ? "an empty list" : "not a list") + " in the case file"));
        return false;
      }
      for (std::size_t k = 0; k < n.size(); ++k) step(std::to_string(k), n[k]);
    }
    paths = std::move(next_paths);
    nodes = std::move(next_nodes);
  }
  for (auto& keys : paths) {
    Override c = o;
    c.keys = std::move(keys);
    out.push_back(std::move(c));
  }
  return true;
}

}  // namespace

std::string Override::path() const { return join_keys(keys, keys.size()); }

Override parse_override(const std::string& arg) {
  auto refuse = [&](const std::string& msg) { throw CaseError({set_problem(arg, "", msg)}); };
  Override o;
  o.arg = arg;
  o.remove = !arg.empty() && arg[0] == '~';
  const std::size_t eq = arg.find('=');
  if (o.remove && eq != std::string::npos)
    refuse("a removal takes no value: `~key.path` removes the key (`~stages.0.kn_N_m`)");
  if (!o.remove && eq == std::string::npos)
    refuse("expected key.path=value (e.g. `pairs.0.kn_N_m=400`), or ~key.path to remove a key");
  const std::size_t from = o.remove ? 1 : 0, to = o.remove ? arg.size() : eq;
  if (!o.remove) o.value = arg.substr(eq + 1);
  // `a[0].b` is read as `a.0.b`
  std::string path;
  for (char c : arg.substr(from, to - from)) {
    if (c == '[') path += '.';
    else if (c != ']') path += c;
  }
  if (path.empty()) refuse(o.remove ? "the key path after `~` is empty" : "the key path before `=` is empty");
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) refuse("the key path `" + arg.substr(from, to - from) + "` has an empty part");
    o.keys.push_back(part);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return o;
}

void apply_overrides(YAML::Node& root, const std::vector<Override>& overrides, const SchemaNode& schema,
                     std::vector<CaseProblem>& problems) {
  if (overrides.empty()) return;
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  for (const Override& o : overrides) {
    if (std::find(o.keys.begin(), o.keys.end(), "*") == o.keys.end()) {
      apply_one(root, o, schema, problems);
      continue;
    }
    std::vector<Override> each;
    if (expand_wildcards(root, o, each, problems))
      for (const Override& c : each)
        if (!apply_one(root, c, schema, problems, true)) break;  // the same key path fails for every item: once
  }
}

std::vector<CaseProblem> attribute_to_overrides(std::vector<CaseProblem> problems,
                                                const std::vector<Override>& overrides) {
  for (CaseProblem& p : problems)
    for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)
      if (under(p.path, it->path())) {
        p.file = "--set " + it->arg;
        p.line = p.column = 0;
        break;
      }
  return problems;
}

std::string set_args(const std::vector<std::string>& overrides) {
  std::string out;
  for (const std::string& o : overrides) {
    const bool plain = std::all_of(o.begin(), o.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._-=,+/:", c);
    });
    std::string q = "'";
    for (char c : o) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    out += " --set " + (plain ? o : q + "'");
  }
  return out;
}

std::uint64_t case_fingerprint(const std::string& case_text, const std::vector<std::string>& overrides) {
  std::string text = case_text;
  for (const std::string& o : overrides) text += "\n--set " + o;
  return binary::fnv1a64(text);
}

}  // namespace tiledem
