// Stage `fill`: the sources the stage names insert granules at random places in their boxes, in
// batches, until their count or mass is in (a source whose box is full tries again kBatchInterval_s
// later, when the granules of the last batch have fallen a little). Ends when every source is done
// (and the kinetic-energy criterion holds, when the stage has one), or at max_duration_s.
#include <algorithm>
#include <cmath>
#include <string>

#include "binary_io.h"
#include "format.h"
#include "insertion.h"
#include "run_context.h"
#include "stage.h"
#include "fill.h"

namespace tiledem {

namespace {

// A fill source whose region is full tries again after this much simulated time, s: long enough for
// the granules of the last batch to fall a little, short enough that the pour looks continuous.
constexpr double kBatchInterval_s = 0.01;

void read(casefile::Context& ctx, const casefile::MapReader& m, const CaseConfig& cfg, StageConfig& s) {
  auto p = std::make_shared<FillParams>();
  std::vector<std::string> known;
  for (const SourceConfig& src : cfg.sources) known.push_back(src.name);
  auto names = m.strings("sources");
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& [name, w] = names[i];
    if (casefile::check_name(ctx, name, known, "source", w, casefile::item_path(m.path("sources"), i)))
      p->sources.push_back(static_cast<std::size_t>(std::find(known.begin(), known.end(), name) - known.begin()));
  }
  s.params = p;
}

// The granules of a `kind: list` source, all at once: each at its place with its velocity and spin.
// One that overlaps a wall (at the walls' pose now) is refused, naming its file:line and the wall.
std::size_t insert_list(RunContext& ctx, const SourceConfig& sc) {
  Engine& eng = ctx.eng;
  for (const GranuleSpec& g : sc.granules)
    for (const auto& w : eng.walls()) {
      SurfacePoint sp;
      if (w->query(g.position_m, g.radius_m, 0.0, sp) && sp.gap < 0)
        throw ConfigError(g.where + ": source '" + sc.name + "': the granule overlaps wall '" + w->name() + "' by " +
                          fmt("%.4g", -sp.gap) + " m (its centre is " + fmt("%.4g", sp.gap + g.radius_m) +
                          " m from the wall, its radius " + fmt("%.4g", g.radius_m) + " m)");
    }
  for (const GranuleSpec& g : sc.granules) {
    const int mat = eng.model().material_index(g.material);
    if (mat < 0) throw ConfigError(g.where + ": unknown material '" + g.material + "'");
    const std::size_t i = eng.add_granule(g.position_m, g.radius_m, mat);
    eng.particles().v[i] = g.velocity_m_s;
    eng.particles().w[i] = g.angular_velocity_rad_s;
  }
  return sc.granules.size();
}

std::string source_key(std::size_t k, const SourceConfig& sc) {
  return "source '" + sc.name + "' (sources[" + std::to_string(k) + "])";
}

// The wall a source follows (`follows`: the case wall's name, matched exactly; a box is six engine
// walls of one case wall, which share one motion, so the first of them), or null.
const Wall* followed_wall(const RunContext& ctx, const SourceConfig& sc) {
  for (std::size_t k = 0; k < ctx.walls.size() && k < ctx.eng.walls().size(); ++k)
    if (ctx.wall_config_name(k) == sc.follows) return ctx.eng.walls()[k].get();
  return nullptr;
}

// A followed wall's translation from its placed pose (m) and its velocity (m/s) now. Throws ConfigError
// when the wall has turned: a box region follows translations only.
void follow(const Wall& w, std::size_t k, const SourceConfig& sc, Vec3& offset, Vec3& velocity) {
  const RigidState& now = w.state();
  const RigidState& rest = w.placement();
  const double angle = (now.orientation * rest.orientation.conjugate()).angle();
  if (angle > 1e-9)
    throw ConfigError(source_key(k, sc) + " follows wall '" + sc.follows + "', which has turned by " +
                      fmt("%.4g", angle) + " rad: a source box follows a wall's translation only");
  offset = now.position - rest.position;
  velocity = now.velocity;
}
std::string allow_empty_hint(std::size_t k) {
  return "; set sources[" + std::to_string(k) + "].allow_empty: true if the case means it to";
}

// Why a source inserted less than asked in a stage that is ending: the stage ran no step, ended before
// the source's start, or `last` (why its last try stopped short; "" after a restart).
std::string why_short(const RunContext& ctx, const SourceConfig& src, const std::string& last) {
  const StageConfig& sc = ctx.stage_cfg();
  if (ctx.eng.steps() == ctx.stage_step0)
    return "the stage ran no step: it lasts " + fmt("%.4g", sc.duration_s > 0 ? sc.duration_s : sc.max_duration_s) +
           " s, less than half the time step " + fmt("%.4g", ctx.dt) + " s; check the densities (kg/m3), stiffnesses "
           "(N/m) and sizes (m)";
  if (ctx.eng.time() - ctx.stage_t0 < src.start_s)
    return "the stage ended before its start_s " + fmt("%.4g", src.start_s) + " s";
  return last.empty() ? "its region stayed full" : last;
}

class FillStage : public Stage {
 public:
  explicit FillStage(const StageConfig& s) : p_(stage_params<FillParams>(s)) {}

  void begin(RunContext& ctx) override {
    progress_.clear();
    for (std::size_t k : p_.sources) {
      Progress pr;
      pr.next_try_s = ctx.eng.time() + ctx.cfg.sources[k].start_s;
      progress_.push_back(pr);
    }
  }

  void before_step(RunContext& ctx) override {
    const double t = ctx.eng.time(), half = 0.5 * ctx.dt;
    for (std::size_t q = 0; q < p_.sources.size(); ++q) {
      Progress& sp = progress_[q];
      if (sp.done || t + half < sp.next_try_s) continue;
      const std::size_t k = p_.sources[q];
      const SourceConfig& sc = ctx.cfg.sources[k];
      if (sc.list) {
        const std::size_t n = insert_list(ctx, sc);
        sp.inserted += static_cast<std::int64_t>(n);
        ctx.counters.inserted += static_cast<std::int64_t>(n);
        for (std::size_t i = ctx.eng.particles().size() - n; i < ctx.eng.particles().size(); ++i)
          sp.mass_kg += ctx.eng.particles().mass(i);
        sp.done = true;
        continue;
      }
      InsertRequest req;
      req.lo = sc.region_lo;
      req.hi = sc.region_hi;
      req.velocity = sc.velocity;
      if (!sc.follows.empty()) {
        const Wall* w = followed_wall(ctx, sc);
        if (!w) throw ConfigError(source_key(k, sc) + " follows wall '" + sc.follows + "', which the run does not have");
        Vec3 offset, v;
        follow(*w, k, sc, offset, v);
        req.lo = req.lo + offset, req.hi = req.hi + offset;
        req.velocity = req.velocity + v;
        for (int c = 0; c < 3; ++c)
          if (req.lo[c] < ctx.cfg.domain_lo[c] || req.hi[c] > ctx.cfg.domain_hi[c])
            throw ConfigError(source_key(k, sc) + ": its box, following wall '" + sc.follows + "', has left the domain at t = " +
                              fmt("%.4g", t) + " s (granules put there would be removed): make `domain` larger");
      }
      req.vertical_cylinder = sc.vertical_cylinder;
      if (sc.count > 0) {
        req.count = sc.count - sp.inserted;
      } else {
        req.count = 0;
        req.mass_kg = sc.mass_kg - sp.mass_kg;
      }
      req.max_packing = sc.packing_fraction;
      req.material = ctx.source_material[k];
      InsertResult r = insert_random(ctx.eng, ctx.sieve, req, ctx.source_rng[k]);
      sp.inserted += r.inserted;
      sp.mass_kg += r.mass_kg;
      ctx.counters.inserted += r.inserted;
      if (r.complete) sp.done = true;
      else sp.next_try_s = t + kBatchInterval_s, sp.why = insert_stop_reason(r, req);
      // Nothing fits in the empty region: no later try can do better
      if (!r.complete && sp.inserted == 0 && r.granules_near == 0 && !sc.allow_empty)
        throw ConfigError(source_key(k, sc) + " inserts no granule: " + insert_stop_reason(r, req) + allow_empty_hint(k));
    }
  }

  bool criterion_met(RunContext& ctx, const std::function<bool()>& ke_low, std::string& reason) override {
    for (const Progress& sp : progress_)
      if (!sp.done) return false;
    if (ctx.stage_cfg().ke_per_granule_j > 0 && !ke_low()) return false;
    reason = "all granules inserted" + (reason.empty() ? std::string() : ", " + reason);
    return true;
  }

  void end(RunContext& ctx) override {
    for (std::size_t q = 0; q < p_.sources.size(); ++q) {
      const Progress& sp = progress_[q];
      const SourceConfig& src = ctx.cfg.sources[p_.sources[q]];
      if (sp.inserted == 0 && !src.allow_empty)
        throw ConfigError(source_key(p_.sources[q], src) + " inserted no granule during stage '" + ctx.stage_cfg().name +
                          "' (" + why_short(ctx, src, sp.why) +
                          ")" + allow_empty_hint(p_.sources[q]));
      std::string what = std::to_string(sp.inserted) + " granules (" + fmt("%.4g", sp.mass_kg * 1e3) + " g)";
      if (sp.done) {
        ctx.say("  source '" + src.name + "': " + what + " inserted");
      } else if (!src.follows.empty() && sp.inserted > 0) {
        // A hopper over a moving wall fills what room its box has, batch by batch, until the stage ends:
        // powder left in it is what a hopper has, not a shortfall
        ctx.say("  source '" + src.name + "' (following wall '" + src.follows + "'): " + what + " inserted, " +
                (src.count > 0 ? std::to_string(src.count - sp.inserted) + " granules"
                               : fmt("%.4g", (src.mass_kg - sp.mass_kg) * 1e3) + " g") +
                " left in it");
      } else {
        ctx.say("  warning: source '" + src.name + "' inserted only " + what + " of " +
                (src.count > 0 ? std::to_string(src.count) + " granules" : fmt("%.4g", src.mass_kg * 1e3) + " g") +
                ": " + why_short(ctx, src, sp.why) +
                (sp.inserted > 0 ? "; make the stage longer, the region larger or packing_fraction higher" : ""));
      }
    }
  }

  void save(std::ostream& o) const override {
    binary::put(o, static_cast<std::uint64_t>(progress_.size()));
    for (const Progress& sp : progress_) {
      binary::put(o, static_cast<char>(sp.done));
      binary::put(o, sp.inserted);
      binary::put(o, sp.mass_kg);
      binary::put(o, sp.next_try_s);
    }
  }
  void load(std::istream& i) override {
    std::uint64_t n = 0;
    binary::get(i, n, "the checkpoint");
    if (n != p_.sources.size()) throw std::runtime_error("the checkpoint was written by a different case (fill sources)");
    progress_.assign(n, Progress{});
    for (Progress& sp : progress_) {
      char c = 0;
      binary::get(i, c, "the checkpoint");
      sp.done = c != 0;
      binary::get(i, sp.inserted, "the checkpoint");
      binary::get(i, sp.mass_kg, "the checkpoint");
      binary::get(i, sp.next_try_s, "the checkpoint");
    }
  }

 private:
  struct Progress {
    bool done = false;          // count or mass reached
    std::int64_t inserted = 0;  // granules inserted in this stage
    double mass_kg = 0;         // their mass, kg
    double next_try_s = 0;      // simulated time of the next insertion batch, s
    std::string why;            // why the last try stopped short, for messages (not checkpointed)
  };
  const FillParams& p_;
  std::vector<Progress> progress_;  // one per source of the stage
};

}  // namespace

StageKind fill_stage() {
  return {"fill", "Insert granules from sources.",
          [] {
            return std::vector<SchemaNode>{
                list_key("sources", "names of the sources that insert during this stage", string_key("", "")).req().items(1)};
          },
          read,
          [](const StageConfig& s, const CaseConfig&) -> std::unique_ptr<Stage> { return std::make_unique<FillStage>(s); }};
}

}  // namespace tiledem
