// Stage plug-ins. A case runs its stages one after another; each stage kind (fill, settle, strike_off,
// move, compress, ...) is one file under src/app/stages/ that owns its schema fragment (the keys only
// that kind takes), its reader (YAML -> its parameters), and its behaviour (begin, a hook before every
// step, its own stop criterion, end, and its state in checkpoints). The registry (stages/registry.cpp)
// lists the kinds; the schema and the case loader take them from there. docs/extending.md: how to add one.
//
// What every stage has in common is the runner's (case keys of every kind): `name`, `duration_s` or
// `max_duration_s`, `ke_per_granule_J` (a kinetic-energy stop criterion, judged from the stage's first
// check after a step and not before `min_duration_s`) and `walls` (the walls that
// follow their motion during the stage; the motion clock of a wall runs only while a stage names it).
#pragma once
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "case_config.h"
#include "case_reader.h"
#include "schema.h"

namespace tiledem {

struct RunContext;

class Stage {
 public:
  virtual ~Stage() = default;
  // At the stage's start (not again when a run restarts in the middle of it).
  virtual void begin(RunContext&) {}
  // Before every time step of the stage.
  virtual void before_step(RunContext&) {}
  // The stage's own stop criterion, checked before every step when the stage has no `duration_s`:
  // true ends the stage, with `reason` for the log and summary.json. `ke_low()` evaluates the case's
  // kinetic-energy criterion (every 100 steps; false when the stage has none). Default: that criterion.
  virtual bool criterion_met(RunContext&, const std::function<bool()>& ke_low, std::string& /*reason*/) {
    return ke_low();
  }
  // At the stage's end, after the runner logged it: report what the stage did.
  virtual void end(RunContext&) {}
  // State for checkpoints (binary); load() restores exactly what save() wrote.
  virtual void save(std::ostream&) const {}
  virtual void load(std::istream&) {}
};

// One stage kind.
struct StageKind {
  std::string name;                        // the `kind` value in the case file
  std::string doc;                         // one line for the reference
  std::vector<SchemaNode> (*fields)();     // the keys only this kind takes (schema variant)
  // Read this kind's keys into cfg (StageConfig::params), with semantic checks as problems in ctx.
  // `case_cfg` holds the sections read before the stages (materials, sources, walls).
  void (*read)(casefile::Context& ctx, const casefile::MapReader& m, const CaseConfig& case_cfg, StageConfig& cfg);
  std::unique_ptr<Stage> (*make)(const StageConfig& cfg, const CaseConfig& case_cfg);
  bool needs_duration = true;              // false: the stage may end at once without `duration_s`/`max_duration_s`
};

// Every stage kind, in the order of the reference.
const std::vector<StageKind>& stage_kinds();
// The kind named `name`, or null.
const StageKind* find_stage_kind(const std::string& name);

// The parameters of kind K of a stage (K derives from StageParams); throws std::logic_error when the
// stage holds another kind's.
template <class K>
const K& stage_params(const StageConfig& s) {
  const K* k = dynamic_cast<const K*>(s.params.get());
  if (!k) throw std::logic_error("stage `" + s.name + "` (" + s.kind + ") has no parameters of this kind");
  return *k;
}

}  // namespace tiledem
