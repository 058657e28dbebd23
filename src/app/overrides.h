// Command-line overrides of a case file: `--set key.path=value` (tiledem run, tiledem sweep).
// `--set '~key.path'` removes a key the file gives (Hydra's override grammar: `~` deletes), so that a
// value the file sets can be left to its default or dropped where another option refuses it
// (`~stages.*.kn_N_m` before `contact.normal=hertz`).
//
// The key path is dot-separated with 0-based list indices (`pairs.0.kn_N_m`, `stages.2.duration_s`,
// `walls.1.motion.speed_m_s`, `gravity_m_s2.2`, `seed`; `pairs[0].kn_N_m` is read the same; `*` for an
// index sets every item of the list: `pairs.*.kn_N_m=400` sets the stiffness of every pair). The value
// text is parsed as YAML (`400`, `mesh`, `[0, 0, 1]`, `{coarse_grain: 2}`). Overrides are applied to the
// parsed YAML tree of the case before the schema check, so a value set on the command line goes through
// exactly the checks of a value in the file. The key path itself is checked against the case schema
// (unknown keys get the nearest valid key) and against the file (a list index must exist); maps the
// file leaves out are created. A problem in or under an overridden key is reported as
// `--set ARG: key.path: message` instead of `file:line:col: key.path: message`.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "schema.h"

namespace YAML {
class Node;
}

namespace tiledem {

// One `--set` argument, split.
struct Override {
  std::string arg;                 // as given: `pairs.0.kn_N_m=400`
  std::vector<std::string> keys;   // `pairs`, `0`, `kn_N_m`
  std::string value;               // `400` (YAML text)
  bool remove = false;             // `~key.path`: remove the key (no value)
  // The key path as the schema check writes it: `pairs[0].kn_N_m`.
  std::string path() const;
};

// Split `key.path=value` at the first `=`, or read `~key.path` (a removal). Throws CaseError (naming the
// argument) when there is no `=`, the key path is empty or has an empty part (`a..b`, `a.`), or a removal
// carries a value (`~a.b=1`).
Override parse_override(const std::string& arg);

// Apply the overrides in order to `root` (the parsed case; an empty document becomes a map). Key paths
// are checked against `schema` (the case schema); every problem is appended to `problems`, named by the
// `--set` argument, and the overrides that have one are not applied. A removal must name a map key: one
// that the file does not give is a problem, except under a `*`, where the items that lack it are left
// as they are (none of them having it is not a problem: the key is then at its default everywhere).
void apply_overrides(YAML::Node& root, const std::vector<Override>& overrides, const SchemaNode& schema,
                     std::vector<CaseProblem>& problems);

// Problems of a case loaded with overrides, re-attributed: one whose key path is an overridden path or
// lies under it is reported against the `--set` argument (the YAML marks of an overridden value point
// into the argument, not into the file). The last override of a path wins, as when applying them.
std::vector<CaseProblem> attribute_to_overrides(std::vector<CaseProblem> problems,
                                                const std::vector<Override>& overrides);

// The overrides as command-line text, ` --set ARG` each, quoted for a POSIX shell where needed.
std::string set_args(const std::vector<std::string>& overrides);

// The fingerprint of a case with its overrides (binary::fnv1a64): the case text alone when there are
// none (so checkpoints written without overrides keep their fingerprint), else the text followed by
// one line `--set ARG` per override, in order. A restart with other --set values is then refused.
std::uint64_t case_fingerprint(const std::string& case_text, const std::vector<std::string>& overrides);

}  // namespace tiledem
