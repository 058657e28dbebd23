#include "runner.h"

#include <omp.h>
#include <unistd.h>

#include <signal.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>

#include "atomic_file.h"
#include "binary_io.h"
#include "case_file.h"
#include "csv_writer.h"
#include "format.h"
#include "input_file.h"
#include "interrupt.h"
#include "mesh.h"
#include "motion_profiles.h"
#include "observer.h"
#include "overrides.h"
#include "plausibility.h"
#include "plot.h"
#include "progress.h"
#include "run_context.h"
#include "scale.h"
#include "sealed_file.h"
#include "signal_scope.h"
#include "sieve.h"
#include "stage.h"
#include "stages/fill.h"
#include "walls_from_case.h"

namespace fs = std::filesystem;

namespace tiledem {

namespace {

// A time step below this is refused: it comes from a stiffness, density or size in the wrong unit (a
// tile-press contact of the stiffest granules, k ~ 1e5 N/m on 10 ug, lasts ~1e-6 s), s.
constexpr double kMinTimeStep_s = 1e-12;
// A run that the stages plan to last more steps than this is refused: at 1e7 steps per hour (a small
// bed on one core) it would take over a year.
constexpr double kMaxSteps = 1e10;

// Neighbour-list pairs (j > i) per granule assumed by the memory estimate: a poured bed at rest, the
// densest state of a fill (tests/app/test_runner.cpp measures it on a settled bed).
constexpr double kPairsPerGranule = 8;

// Stop criteria on the kinetic energy are evaluated every this many steps (an O(N) reduction).
constexpr std::int64_t kKineticEnergyEvery = 100;

// Version 02: stages and observers keep their own state (stage and observer plug-ins).
// Version 03: sealed with a CRC-32 (sealed_file.h); the hashes of the files the case reads; the time
// series and frames written so far (exactly-once records after a restart).
// Version 04: each completed stage's removals (left the domain, struck off).
const char kCheckpointMagic[16] = "TILEDEM-CKPT-04";

// A checkpoint larger than this is refused before it is read (a device or a wrong path), bytes.
constexpr std::uintmax_t kMaxCheckpointBytes = std::uintmax_t(1) << 40;

// A file the case reads besides its own text (a mesh, a motion table), with the FNV-1a hash of its
// bytes: a restart refuses a file that changed since the checkpoint.
struct InputFile {
  std::string what;  // e.g. "walls[1].file, the mesh of wall 'punch'"
  std::string path;  // as resolved by the case loader
  std::uint64_t hash = 0;
};

// The files the case reads, each checked (a regular file of bounded size, input_file.h) and hashed
// before anything else opens it. Throws ConfigError naming the file and its key.
std::vector<InputFile> input_files(const CaseConfig& cfg) {
  std::vector<InputFile> r;
  auto add = [&](const std::string& what, const std::string& path, std::uintmax_t max_bytes) {
    try {
      r.push_back({what, path, binary::fnv1a64(read_input_file(path, what, max_bytes))});
    } catch (const InputFileError& e) {
      throw ConfigError(e.what());
    }
  };
  for (std::size_t w = 0; w < cfg.walls.size(); ++w) {
    const WallConfig& wc = cfg.walls[w];
    const std::string key = "walls[" + std::to_string(w) + "]";
    if (wc.kind == "mesh" && !wc.file.empty())
      add(key + ".file, the mesh of wall '" + wc.name + "'", wc.file, kMaxMeshFileBytes);
    if (wc.motion.kind == "table" && !wc.motion.table_file.empty())
      add(key + ".motion.file, the motion table of wall '" + wc.name + "'", wc.motion.table_file, kMaxTableFileBytes);
  }
  for (std::size_t s = 0; s < cfg.sources.size(); ++s)
    if (!cfg.sources[s].granules_file.empty())
      add("sources[" + std::to_string(s) + "].file, the granules of source '" + cfg.sources[s].name + "'",
          cfg.sources[s].granules_file, kMaxTableFileBytes);
  return r;
}

// True for the temporary names atomic_file.h writes for `pattern` (an observer's file): NAME.tmp.PID.
bool is_temporary_of(const std::string& name, const std::string& pattern) {
  const std::size_t p = name.rfind(".tmp.");
  if (p == std::string::npos || p + 5 == name.size()) return false;
  for (std::size_t k = p + 5; k < name.size(); ++k)
    if (!std::isdigit(static_cast<unsigned char>(name[k]))) return false;
  return file_name_matches(name.substr(0, p), pattern);
}

double wall_clock() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

using binary::put;
using binary::put_str;
template <class T>
void get(std::istream& i, T& v) { binary::get(i, v, "the checkpoint"); }
void get_str(std::istream& i, std::string& s) { binary::get_str(i, s, "the checkpoint"); }

void put_stage(std::ostream& o, const StageSummary& s) {
  put_str(o, s.name);
  put_str(o, s.kind);
  put(o, s.start_s);
  put(o, s.end_s);
  put(o, s.steps);
  put(o, s.wall_time_s);
  put_str(o, s.end_reason);
  put(o, s.left_domain);
  put(o, s.struck_off);
}
void get_stage(std::istream& i, StageSummary& s) {
  get_str(i, s.name);
  get_str(i, s.kind);
  get(i, s.start_s);
  get(i, s.end_s);
  get(i, s.steps);
  get(i, s.wall_time_s);
  get_str(i, s.end_reason);
  get(i, s.left_domain);
  get(i, s.struck_off);
  if (s.left_domain < 0 || s.struck_off < 0) throw std::runtime_error("a stage's removal count is negative");
}

// The runner's own state in a checkpoint (stages and observers keep theirs).
struct RunState {
  bool stage_started = false;      // the current stage's start actions are done
  double stage_wall_before = 0;    // wall time spent in it by earlier sessions, s
  double wall_before = 0;          // wall time of the time loop in earlier sessions, s
  std::vector<StageSummary> stages;  // stages completed
};

}  // namespace

// ---- Free functions ------------------------------------------------------------------------------


std::string column_safe(const std::string& name) {
  std::string r;
  for (char c : name) r += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-') ? c : '_';
  return r.empty() ? "wall" : r;
}

const char* tiledem_version() {
#ifdef TILEDEM_VERSION
  return TILEDEM_VERSION;  // project(VERSION) in CMakeLists.txt
#else
  return "unknown";
#endif
}

std::string default_sdf_cache_dir(const std::string& out_dir) {
  const char* x = std::getenv("XDG_CACHE_HOME");
  if (x && *x) return (fs::path(x) / "tiledem" / "sdf").string();
  const char* h = std::getenv("HOME");
  if (h && *h) return (fs::path(h) / ".cache" / "tiledem" / "sdf").string();
  return (fs::absolute(fs::path(out_dir)).parent_path() / ".sdf-cache").string();
}

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::completed: return "completed";
    case RunStatus::failed: return "failed";
    case RunStatus::interrupted: return "interrupted";
    case RunStatus::stopped: return "stopped";
  }
  return "unknown";
}

// ---- Runner --------------------------------------------------------------------------------------

struct Runner::Impl {
  CaseConfig cfg;
  RunOptions opt;
  std::ostream* log = nullptr;
  bool clear_line = false;  // messages share the terminal with the progress bar

  std::unique_ptr<SieveSampler> sieve;
  std::unique_ptr<Engine> eng;
  std::vector<CaseWall> walls;            // one per engine wall, same order
  std::vector<int> source_material;
  std::vector<int> granule_material;      // every material a granule of the case has (time step, contact times)
  std::vector<std::mt19937_64> source_rng;
  ContactModel base_model;                // the case's pair coefficients (a stage may change them)
  double dt = 0, contact_time = 0, stable_limit = 0, k_max = 0, r_min = 0, r_max = 0;
  std::string out, ckpt_path;
  std::vector<InputFile> inputs;          // the files the case reads, hashed for checkpoints

  RunCounters counters;
  RunState st;
  std::unique_ptr<RunContext> ctx;
  std::vector<std::unique_ptr<Stage>> stages;      // one per case stage
  std::vector<std::unique_ptr<Observer>> observers;
  std::vector<std::string> observer_names;          // their kinds, for checkpoints
  bool restarted = false;
  double session_wall0 = 0;   // wall clock when run() started the loop, s
  std::int64_t session_step0 = 0;  // the engine step then
  double stage_wall0 = 0;     // wall clock when the current stage (or its continuation) started, s
  EngineTimers stage_tm0;     // the engine's section timers then
  int stage_builds0 = 0;      // and its neighbour-list builds
  void mark_stage_clock() {
    stage_wall0 = wall_clock();
    stage_tm0 = eng->timers();
    stage_builds0 = eng->neighbours().builds;
  }

  // Messages. While a progress bar shares the terminal they go through it: the bar line is erased,
  // the message printed, and the bar redrawn below it at the next update.
  Progress* bar = nullptr;
  void say(const std::string& line) {
    if (bar && clear_line) {
      bar->message(line, log);
      return;
    }
    *log << line << "\n";
    log->flush();
  }

  // -- Setup ----------------------------------------------------------------------------------------
  void build();
  void set_time_step();
  void check_time_step(const StageConfig* sc);
  double check_granule_memory(double limit, const std::string& limit_name);  // refuse a time step too small for the case (sc: a stage's own)
  void stage_contact(const StageConfig* sc);
  void make_plugins();
  void prepare_outputs();
  void load_checkpoint();

  // -- Loop -----------------------------------------------------------------------------------------
  void begin_stage();
  bool stage_done(std::string& reason);
  void end_stage(const std::string& reason);
  void stage_removals(StageSummary& ss) const;
  void check_crossings() const;

  // -- Outputs --------------------------------------------------------------------------------------
  void write_checkpoint();
  RunSummary summary(bool with_current_stage) const;
  void finish_observers(RunResult& res);
  void print_timers(double loop_wall) const;

  double session_wall() const { return session_wall0 > 0 ? wall_clock() - session_wall0 : 0.0; }
  std::int64_t granules() const { return static_cast<std::int64_t>(eng->particles().size()); }
  std::int32_t& stage() { return ctx->stage; }
  const StageConfig& stage_cfg() const { return ctx->stage_cfg(); }
};

void Runner::Impl::build() {
  // Magnitudes that fit no powder (a unit slip, most likely): said before anything large is built
  for (const std::string& w : plausibility_warnings(cfg)) say("warning: " + w);
  // The files the case reads: regular files of bounded size, hashed for checkpoints, before any is opened
  inputs = input_files(cfg);

  // Contact law and granule sizes
  ContactModel model(cfg.materials, cfg.pairs, cfg.law, cfg.file);
  sieve = std::make_unique<SieveSampler>(cfg.sieve, cfg.file + ": sieve");
  r_min = 0.5 * sieve->d_min();
  r_max = 0.5 * sieve->d_max();
  for (const SourceConfig& s : cfg.sources) {
    int m = model.material_index(s.material);
    if (m < 0) throw ConfigError(cfg.file + ": source '" + s.name + "': unknown material '" + s.material + "'");
    source_material.push_back(m);
    // Listed granules: their sizes and materials count for the time step and the walls too
    for (const GranuleSpec& g : s.granules) {
      r_min = std::min(r_min, g.radius_m);
      r_max = std::max(r_max, g.radius_m);
      const int gm = model.material_index(g.material);
      if (gm >= 0) granule_material.push_back(gm);
    }
    if (!s.list || s.granules.empty()) granule_material.push_back(m);
  }

  // Engine
  EngineSettings es;
  es.skin = cfg.neighbour.skin_m ? *cfg.neighbour.skin_m : 0.1 * std::min(sieve->d_min(), 2 * r_min);
  es.gravity = cfg.gravity;
  es.air = cfg.air;
  es.domain_lo = cfg.domain_lo;
  es.domain_hi = cfg.domain_hi;
  eng = std::make_unique<Engine>(model, es);
  eng->set_hertz_impact_speed(cfg.time_step.hertz_impact_speed_m_s);
  base_model = eng->model();
  set_time_step();

  // Memory: the granules the fill stages will insert and their neighbour lists, before any exists
  const double limit = opt.max_memory_bytes > 0 ? opt.max_memory_bytes : available_memory_bytes();
  const std::string limit_name = opt.max_memory_bytes > 0 ? "the --max-memory limit " + format_bytes(limit)
                                                          : "the " + format_bytes(limit) + " of memory available (MemAvailable)";
  const double granule_bytes = check_granule_memory(limit, limit_name);

  // Walls
  WallSizing ws;
  ws.memory_budget_bytes = limit > 0 ? limit - granule_bytes : INFINITY;
  ws.memory_limit = limit_name;
  ws.r_min_m = r_min;
  ws.r_max_m = r_max;
  ws.skin_m = es.skin;
  ws.domain_lo = cfg.domain_lo;
  ws.domain_hi = cfg.domain_hi;
  ws.sdf_cache_dir = opt.sdf_cache_dir.empty() ? default_sdf_cache_dir(out) : opt.sdf_cache_dir;
  walls = walls_from_case(cfg, eng->model(), ws, *log);
  for (CaseWall& w : walls) eng->add_wall(std::move(w.wall));

  // Walls with a motion that no stage moves stay at their start pose: say so
  for (const WallConfig& w : cfg.walls) {
    if (w.motion.kind == "fixed") continue;
    bool named = false;
    for (const StageConfig& s : cfg.stages)
      named |= std::find(s.walls.begin(), s.walls.end(), w.name) != s.walls.end();
    if (!named)
      say("note: wall '" + w.name + "' has a " + w.motion.kind +
          " motion but no stage names it, so it stays at its start pose (only the walls a stage names move)");
  }

  // Sources that no fill stage names insert nothing: say so (a hopper a case offers, switched on by a --set)
  for (std::size_t k = 0; k < cfg.sources.size(); ++k) {
    bool named = false;
    for (const StageConfig& s : cfg.stages)
      if (const auto* fp = dynamic_cast<const FillParams*>(s.params.get()))
        named |= std::find(fp->sources.begin(), fp->sources.end(), k) != fp->sources.end();
    if (!named) say("note: source '" + cfg.sources[k].name + "' is named by no `fill` stage, so it inserts nothing");
  }

  // Sources: random states
  source_rng.resize(cfg.sources.size());
  for (std::size_t k = 0; k < cfg.sources.size(); ++k) source_rng[k].seed(cfg.sources[k].seed);
}

// The case-file key of the pair with the largest `what` (kn_N_m or damping_Ns_m), e.g.
// "pairs[0].kn_N_m = 1e+300 N/m"; "" when no pair has one. Under the hysteretic law the stiffness is
// the unloading one, k2 = k2_over_k1 x kn_N_m, and both keys are named.
std::string pair_key(const CaseConfig& cfg, bool damping) {
  const bool k2 = !damping && cfg.law.normal == NormalLaw::hysteretic;
  int best = -1;
  double v = -1;
  for (std::size_t k = 0; k < cfg.pairs.size(); ++k) {
    const PairConfig& p = cfg.pairs[k];
    const double x = damping ? p.damping_ns_m.value_or(-1) : p.kn_n_m * (k2 ? p.k2_over_k1 : 1.0);
    if (x > v) v = x, best = static_cast<int>(k);
  }
  if (best < 0 || v < 0) return "";
  const std::string pair = "pairs[" + std::to_string(best) + "].";
  const std::string cg = cfg.coarse_grain > 1 ? " (after coarse-graining)" : "";
  if (k2) {
    const PairConfig& p = cfg.pairs[best];
    return pair + "kn_N_m = " + fmt("%.4g", p.kn_n_m) + " N/m x " + pair + "k2_over_k1 = " + fmt("%.4g", p.k2_over_k1) +
           ": k2 = " + fmt("%.4g", v) + " N/m" + cg;
  }
  return pair + (damping ? "damping_Ns_m = " : "kn_N_m = ") + fmt("%.4g", v) + (damping ? " N s/m" : " N/m") + cg;
}

void Runner::Impl::set_time_step() {
  // The lightest granule: the smallest diameter of the sieve, the lowest density of the source materials
  double rho = INFINITY;
  int rho_material = -1;
  auto lighter = [&](int m) {
    if (eng->model().density(m) < rho) rho = eng->model().density(m), rho_material = m;
  };
  for (int m : granule_material) lighter(m);
  if (!std::isfinite(rho))
    for (int m = 0; m < eng->model().material_count(); ++m) lighter(m);
  const double m_min = rho * 4.0 / 3.0 * M_PI * r_min * r_min * r_min;
  const std::string lightest =
      "the lightest granule (density_kg_m3 = " + fmt("%.4g", rho) + " of material '" +
      (rho_material >= 0 && rho_material < static_cast<int>(cfg.materials.size()) ? cfg.materials[rho_material].name
                                                                                 : std::string("?")) +
      "', diameter " + fmt("%.4g", 2 * r_min) + " m, the smallest of sieve.sizes_m)";
  if (!(m_min > 1e-300) || !std::isfinite(m_min))
    throw ConfigError(cfg.file + ": " + lightest + " has a mass of " + fmt("%.4g", m_min) +
                      " kg, which no time step can follow: give the density in kg/m3 (e.g. 1650) and the sizes in m");
  TimeStepInfo info = Engine::time_step_info(eng->model(), r_min, m_min, cfg.time_step.hertz_impact_speed_m_s);
  contact_time = info.contact_time;
  stable_limit = info.stable_limit;
  k_max = info.k_max;
  const std::string damping = info.zeta_max > 1 ? pair_key(cfg, true) : "";
  const std::string damping_note =
      damping.empty() ? "" : " (" + damping + " gives a damping ratio of " + fmt("%.4g", info.zeta_max) + ")";
  if (cfg.time_step.dt_s) {
    dt = *cfg.time_step.dt_s;
    try {
      eng->set_time_step(dt, info);
    } catch (const ConfigError& e) {
      throw ConfigError(cfg.file + ": time_step.dt_s: " + e.what() + damping_note + ", or leave dt_s out to use safety x t_c");
    }
  } else {
    if (!(info.contact_time > 0))
      throw ConfigError(cfg.file + ": cannot derive a time step: no contact pair has a stiffness; give time_step.dt_s");
    dt = cfg.time_step.safety * info.contact_time;
    // Heavy damping lowers the stability limit below safety x t_c: take half the limit instead
    if (dt > 0.5 * info.stable_limit) {
      say("note: time step " + fmt("%.4g", 0.5 * info.stable_limit) + " s, half the stability limit " +
          fmt("%.4g", info.stable_limit) + " s of the damped contact" + damping_note + ", instead of time_step.safety x t_c = " +
          fmt("%.4g", dt) + " s");
      dt = 0.5 * info.stable_limit;
    }
    try {
      eng->set_time_step(dt, info);
    } catch (const ConfigError& e) {
      throw ConfigError(cfg.file + ": time_step.safety: " + e.what());
    }
  }
  // The gas's drag is explicit at the half-step velocity (src/engine/fluid.h): stable for dt < 2 tau_eff
  // and first-order accurate in dt / tau_eff; dt <= tau_p / (200 C) keeps it stable up to Re = 1000
  if (cfg.air.drag != DragLaw::none) {
    const double tau = AirForce(cfg.air, cfg.gravity).response_time(rho, r_min);
    if (dt > tau / 200)
      throw ConfigError(cfg.file + ": air: the time step " + fmt("%.4g", dt) + " s is above 1/200 of the drag response time " +
                        "rho_p d^2 / (18 mu C) = " + fmt("%.4g", tau) + " s of " + lightest +
                        " (the explicit drag would be inaccurate or unstable): check air.viscosity_Pa_s (Pa s, air 1.81e-5) "
                        "and air.drag_correction, or use a smaller time_step.dt_s");
  }
  check_time_step(nullptr);
}

void Runner::Impl::check_time_step(const StageConfig* sc) {
  const std::string key = cfg.time_step.dt_s ? "time_step.dt_s = " + fmt("%.4g", dt) + " s"
                                              : "the time step " + fmt("%.4g", dt) + " s (time_step.safety x contact time)";
  const std::string stiff = sc && sc->kn_n_m ? "stage '" + sc->name + "' kn_N_m = " + fmt("%.4g", *sc->kn_n_m) + " N/m"
                                              : pair_key(cfg, false);
  const std::string why = "; the stiffest contact (" + (stiff.empty() ? "k = " + fmt("%.4g", k_max) + " N/m" : stiff) +
                          ") and the lightest granule give a contact time of " + fmt("%.4g", contact_time) +
                          " s: check the stiffness (N/m), the density (kg/m3) and the sizes (m)";
  if (dt < kMinTimeStep_s)
    throw ConfigError(cfg.file + ": " + key + " is below " + fmt("%g", kMinTimeStep_s) + " s, too small to simulate anything" + why);
  // The planned simulated time: every stage's duration_s or max_duration_s (only this stage's, for a
  // stage with its own stiffness)
  double planned = 0;
  for (const StageConfig& s : cfg.stages)
    if (!sc || &s == sc) planned += s.duration_s > 0 ? s.duration_s : s.max_duration_s;
  const double steps = planned / dt;
  if (steps > kMaxSteps)
    throw ConfigError(cfg.file + ": " + key + " would take " + fmt("%.3g", steps) + " steps for the " +
                      fmt("%.4g", planned) + " s the stages plan" + (sc ? " (stage '" + sc->name + "')" : "") +
                      ", more than " + fmt("%.0e", kMaxSteps) + why);
}


// Granules the fill stages insert, and the memory they and their neighbour lists take (bytes); refused
// with the source's key when it exceeds `limit` (bytes; 0: unknown, no check).
double Runner::Impl::check_granule_memory(double limit, const std::string& limit_name) {
  // The number-mean granule volume of the sieve, for sources given by mass: 4096 draws of a fixed seed
  // (the mean of a sample: within ~3 % for a sieve spanning a factor 3 in diameter)
  double mean_volume = 0;
  {
    std::mt19937_64 rng(1);
    constexpr int kDraws = 4096;
    for (int k = 0; k < kDraws; ++k) {
      int cls;
      const double d = sieve->draw(rng, cls);
      mean_volume += M_PI / 6 * d * d * d / kDraws;
    }
  }
  double total = 0, largest = -1;
  std::string largest_key;
  for (const StageConfig& st : cfg.stages) {
    if (st.kind != "fill") continue;
    for (std::size_t k : stage_params<FillParams>(st).sources) {
      const SourceConfig& src = cfg.sources[k];
      const double rho = eng->model().density(source_material[k]);
      const double n = src.count > 0 ? static_cast<double>(src.count) : src.mass_kg / (rho * mean_volume);
      total += n;
      if (n > largest) {
        largest = n;
        largest_key = "source '" + src.name + "' (sources[" + std::to_string(k) + "]." +
                      (src.count > 0 ? "count = " + std::to_string(src.count)
                                     : "mass_kg = " + fmt("%.4g", src.mass_kg) + " kg, about " + fmt("%.3g", n) +
                                           " granules of density " + fmt("%.4g", rho) + " kg/m3") +
                      (cfg.coarse_grain > 1 ? ", after coarse-graining" : "") + ")";
      }
    }
  }
  // No more can exist at once than the domain holds at the densest packing of spheres (0.74; granules
  // leaving it are removed)
  const Vec3 span = cfg.domain_hi - cfg.domain_lo;
  const double room = 0.74 * span.x * span.y * span.z / mean_volume;
  const double n = std::min(total, room);
  const double bytes = estimate_engine_memory_bytes(n, eng->model().history_size(), kPairsPerGranule);
  if (limit > 0 && bytes > limit)
    throw ConfigError(cfg.file + ": " + largest_key + ": the fill stages insert about " + fmt("%.4g", total) +
                      " granules" + (room < total ? " (" + fmt("%.4g", room) + " fill the domain)" : std::string()) +
                      ", which need about " + format_bytes(bytes) + " (" +
                      fmt("%.0f", bytes / std::max(n, 1.0)) + " B per granule: its arrays and about " +
                      fmt("%.0f", kPairsPerGranule) + " neighbour-list pairs), more than " + limit_name +
                      ": insert fewer granules (or coarse-grain with scale.coarse_grain)");
  return bytes;
}

// The contact pairs of stage `sc` (null: the case's own): every pair's normal stiffness set to the
// stage's `kn_N_m`, and the time step derived again from them (an explicit dt_s stays).
void Runner::Impl::stage_contact(const StageConfig* sc) {
  const ContactModel& m = base_model;
  for (int a = 0; a < m.material_count(); ++a)
    for (int b = a; b < m.material_count(); ++b) {
      if (!m.has_pair(a, b)) continue;
      PairCoeffs c = m.coeffs(a, b);
      if (sc && sc->kn_n_m) c.kn = *sc->kn_n_m;
      eng->set_pair_coeffs(a, b, c);
    }
  set_time_step();
  if (sc && sc->kn_n_m) check_time_step(sc);
  if (ctx) ctx->dt = dt;
}

void Runner::Impl::make_plugins() {
  ctx = std::make_unique<RunContext>(cfg, *eng, walls, *sieve, source_material, source_rng, counters, out);
  ctx->dt = dt;
  ctx->contact_time = contact_time;
  ctx->stable_limit = stable_limit;
  ctx->plots = opt.plots;
  ctx->say = [this](const std::string& l) { say(l); };
  ctx->write_checkpoint = [this]() { write_checkpoint(); };
  ctx->summary = [this](bool cur) { return summary(cur); };
  for (const StageConfig& s : cfg.stages) {
    const StageKind* k = find_stage_kind(s.kind);
    if (!k) throw ConfigError(cfg.file + ": stage '" + s.name + "': unknown kind '" + s.kind + "'");
    stages.push_back(k->make(s, cfg));
  }
  // Observers in the case's order, the checkpoint last: it saves the others' state after their step
  std::vector<const ObserverConfig*> order;
  for (const ObserverConfig& o : cfg.output.observers)
    if (o.kind != "checkpoint") order.push_back(&o);
  for (const ObserverConfig& o : cfg.output.observers)
    if (o.kind == "checkpoint") order.push_back(&o);
  for (const ObserverConfig* o : order) {
    const ObserverKind* k = find_observer_kind(o->kind);
    if (!k) throw ConfigError(cfg.file + ": unknown observer kind '" + o->kind + "'");
    observers.push_back(k->make(*o, *ctx, opt));
    observer_names.push_back(o->kind);
  }
}

void Runner::Impl::prepare_outputs() {
  fs::create_directories(out);
  ckpt_path = (fs::path(out) / "checkpoint.state").string();
  std::vector<std::string> patterns{"checkpoint.state"};
  for (const auto& o : observers)
    for (const std::string& f : o->files()) patterns.push_back(f);
  // Temporaries a killed run left (NAME.tmp.PID of the observers' files): never complete, always ours
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    for (const std::string& p : patterns)
      if (is_temporary_of(n, p)) {
        fs::remove(e.path());
        break;
      }
  }
  if (opt.restart) {
    load_checkpoint();
    restarted = true;
  } else {
    // A fresh run: the outputs of an earlier run in this folder go (only the observers' own file names)
    bool cleared = false;
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string n = e.path().filename().string();
      for (const std::string& p : patterns)
        if (file_name_matches(n, p)) {
          cleared |= fs::remove(e.path());
          break;
        }
    }
    if (cleared) say("note: removed the outputs of an earlier run in " + out + " (continue a run with --restart)");
  }
  for (const auto& o : observers) o->start(*ctx, restarted);
}

void Runner::Impl::load_checkpoint() {
  std::error_code ec;
  if (!fs::exists(ckpt_path, ec))
    throw ConfigError("cannot restart: there is no checkpoint " + ckpt_path +
                      " (the run wrote none: set output.checkpoint_every_s, or it ran with another --out)");
  std::string bytes;
  try {
    bytes = read_input_file(ckpt_path, "the checkpoint", kMaxCheckpointBytes);
  } catch (const InputFileError& e) {
    throw ConfigError(std::string("cannot restart: ") + e.what());
  }
  try {
    // The checksum first: nothing is parsed from a file that is not exactly what was written
    if (bytes.size() >= 13 && bytes.compare(0, 13, "TILEDEM-CKPT-") == 0 &&
        bytes.compare(0, sizeof kCheckpointMagic, kCheckpointMagic, sizeof kCheckpointMagic) != 0)
      throw std::runtime_error("it was written by another version of tiledem (format " + bytes.substr(13, 2) +
                               ", this one reads " + std::string(kCheckpointMagic + 13, 2) + ")");
    std::istringstream in(std::string(unseal_file(bytes)));
    char magic[16];
    in.read(magic, sizeof magic);
    if (!in || std::memcmp(magic, kCheckpointMagic, sizeof magic) != 0) throw std::runtime_error("it is not a tiledem checkpoint");
    std::uint64_t fp;
    std::uint32_t nstages, nsources, nwalls, nfiles;
    get(in, fp);
    get(in, nfiles);
    if (nfiles > 2 * cfg.walls.size() + 16) throw std::runtime_error("field `input files` is corrupt (" + std::to_string(nfiles) + " files)");
    std::vector<InputFile> saved(nfiles);
    for (InputFile& x : saved) {
      get_str(in, x.what);
      get_str(in, x.path);
      get(in, x.hash);
    }
    get(in, nstages);
    get(in, nsources);
    get(in, nwalls);
    if (fp != opt.case_fingerprint)
      throw ConfigError("cannot restart from " + ckpt_path + ": the case file " + cfg.file +
                        " or its --set values changed since the checkpoint was written; a restart continues "
                        "the same case (run without --restart to start over)");
    for (const InputFile& now : inputs) {
      auto it = std::find_if(saved.begin(), saved.end(), [&](const InputFile& x) { return x.what == now.what; });
      if (it == saved.end() || it->path != now.path)
        throw ConfigError("cannot restart from " + ckpt_path + ": the case reads " + now.path + " as " + now.what +
                          ", which the checkpoint's run did not read (run without --restart to start over)");
      if (it->hash != now.hash)
        throw ConfigError("cannot restart from " + ckpt_path + ": " + now.path + " (" + now.what +
                          ") changed since the checkpoint was written; a restart continues the same inputs "
                          "(restore the file, or run without --restart to start over)");
    }
    if (saved.size() != inputs.size())
      throw ConfigError("cannot restart from " + ckpt_path + ": the checkpoint's run read " + std::to_string(saved.size()) +
                        " mesh and table files, this case reads " + std::to_string(inputs.size()));
    if (nstages != cfg.stages.size() || nsources != cfg.sources.size() || nwalls != eng->walls().size())
      throw std::runtime_error("it was written by a different case (" + std::to_string(nstages) + " stages, " +
                               std::to_string(nsources) + " sources, " + std::to_string(nwalls) + " walls)");
    // The runner
    char c;
    get(in, ctx->stage);
    if (ctx->stage < 0 || ctx->stage > static_cast<std::int32_t>(cfg.stages.size()))
      throw std::runtime_error("field `stage` is corrupt (stage index " + std::to_string(ctx->stage) + " of " +
                               std::to_string(cfg.stages.size()) + " stages)");
    get(in, c);
    st.stage_started = c != 0;
    get(in, ctx->stage_t0);
    get(in, ctx->stage_step0);
    get(in, st.stage_wall_before);
    get(in, st.wall_before);
    get(in, counters.inserted);
    get(in, counters.struck);
    get(in, counters.particle_steps);
    get(in, counters.bed_version);
    for (std::mt19937_64& r : source_rng) {
      std::string text;
      get_str(in, text);
      std::istringstream rs(text);
      rs >> r;
      if (!rs) throw std::runtime_error("field `source random state` is corrupt");
    }
    std::uint64_t n;
    get(in, n);
    if (n > cfg.stages.size() || n != static_cast<std::uint64_t>(std::max(ctx->stage, 0)))
      throw std::runtime_error("field `completed stages` is corrupt (" + std::to_string(n) + " completed, at stage index " +
                               std::to_string(ctx->stage) + ")");
    st.stages.resize(n);
    for (StageSummary& s : st.stages) get_stage(in, s);
    // The current stage, the observers
    if (ctx->in_stage() && st.stage_started) stages[static_cast<std::size_t>(ctx->stage)]->load(in);
    get(in, n);
    if (n != observers.size()) throw std::runtime_error("it was written with other outputs (observers)");
    for (std::size_t k = 0; k < observers.size(); ++k) {
      std::string name;
      get_str(in, name);
      if (name != observer_names[k]) throw std::runtime_error("it was written with other outputs (observer " + name + ")");
      observers[k]->load(in);
    }
    eng->load(in);
    if (in.peek() != std::char_traits<char>::eof()) throw std::runtime_error("it has unread bytes after the engine state");
    if (counters.inserted < 0 || counters.struck < 0 || !(counters.particle_steps >= 0))
      throw std::runtime_error("field `counters` is corrupt");
    if (ctx->stage_step0 < 0 || ctx->stage_step0 > eng->steps() || !(ctx->stage_t0 <= eng->time()))
      throw std::runtime_error("field `stage start` is corrupt (step " + std::to_string(ctx->stage_step0) + ")");
    // A stage with its own stiffness: its pairs again (the engine's time step is the checkpoint's)
    if (ctx->in_stage() && st.stage_started && stage_cfg().kn_n_m) {
      const double saved = eng->dt();
      stage_contact(&stage_cfg());
      if (dt != saved) throw std::runtime_error("its time step differs from the case's");
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError("cannot restart from " + ckpt_path + ": " + e.what());
  }
  say("restarting from " + ckpt_path + " at t = " + fmt("%.6g", eng->time()) + " s (step " +
      std::to_string(eng->steps()) + ", stage '" + (ctx->in_stage() ? stage_cfg().name : std::string("end")) + "', " +
      std::to_string(granules()) + " granules)");
}

// ---- Stages ----------------------------------------------------------------------------------------

void Runner::Impl::begin_stage() {
  const StageConfig& sc = stage_cfg();
  const double t = eng->time();
  st.stage_started = true;
  ctx->stage_t0 = t;
  ctx->stage_step0 = eng->steps();
  st.stage_wall_before = 0;
  if (sc.kn_n_m) {
    stage_contact(&sc);
    say("[" + sc.name + "] contact stiffness " + fmt("%.6g", *sc.kn_n_m) + " N/m, time step " + fmt("%.4g", dt) + " s");
  }
  // Only the walls this stage names move
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const std::string& n = ctx->wall_config_name(w);
    const bool named = std::find(sc.walls.begin(), sc.walls.end(), n) != sc.walls.end();
    eng->walls()[w]->set_active(named, t);
    if (named && sc.servo_target_pa && eng->walls()[w]->set_motion_target(*sc.servo_target_pa))
      say("[" + sc.name + "] wall '" + n + "' holds " + fmt("%.6g", *sc.servo_target_pa) + " Pa");
  }
  stages[static_cast<std::size_t>(stage())]->begin(*ctx);
  for (const auto& o : observers) o->stage_begin(*ctx);
}

bool Runner::Impl::stage_done(std::string& reason) {
  const StageConfig& sc = stage_cfg();
  const double ts = eng->time() - ctx->stage_t0, half = 0.5 * dt;
  const std::int64_t ks = eng->steps() - ctx->stage_step0;
  if (sc.duration_s > 0) {
    if (ts + half >= sc.duration_s) {
      reason = "duration " + fmt("%.6g", sc.duration_s) + " s";
      return true;
    }
    return false;
  }
  // The kinetic-energy criterion, every kKineticEnergyEvery steps; never before the stage has run a
  // step (the state has not yet felt the stage's conditions, e.g. a new stiffness) nor before min_duration_s
  auto ke_low = [&]() {
    if (!(sc.ke_per_granule_j > 0) || ks == 0 || ks % kKineticEnergyEvery != 0) return false;
    if (granules() == 0) {
      reason = "no granules";
      return true;
    }
    const double ke = eng->kinetic_energy() / static_cast<double>(granules());
    if (ke < sc.ke_per_granule_j) {
      reason = "kinetic energy per granule " + fmt("%.3g", ke) + " J below " + fmt("%.3g", sc.ke_per_granule_j) + " J";
      return true;
    }
    return false;
  };
  if (ts + half >= sc.min_duration_s && stages[static_cast<std::size_t>(stage())]->criterion_met(*ctx, ke_low, reason))
    return true;
  if (ts + half >= sc.max_duration_s) {
    reason = "max_duration_s " + fmt("%.6g", sc.max_duration_s) + " s reached";
    if (sc.ke_per_granule_j > 0 && granules() > 0)
      reason += " (kinetic energy per granule " + fmt("%.3g", eng->kinetic_energy() / granules()) + " J)";
    return true;
  }
  return false;
}

void Runner::Impl::end_stage(const std::string& reason) {
  const StageConfig& sc = stage_cfg();
  const double t = eng->time();
  for (const auto& o : observers) o->stage_end(*ctx);
  StageSummary ss;
  ss.name = sc.name;
  ss.kind = sc.kind;
  ss.start_s = ctx->stage_t0;
  ss.end_s = t;
  ss.steps = eng->steps() - ctx->stage_step0;
  ss.wall_time_s = st.stage_wall_before + (wall_clock() - stage_wall0);
  ss.end_reason = reason;
  stage_removals(ss);
  st.stages.push_back(ss);
  std::string removed;
  if (ss.left_domain > 0) removed += std::to_string(ss.left_domain) + " left the domain";
  if (ss.struck_off > 0) removed += (removed.empty() ? "" : ", ") + std::to_string(ss.struck_off) + " struck off";
  say("[" + sc.name + "] done at t = " + fmt("%.6g", t) + " s after " + std::to_string(ss.steps) + " steps (" +
      fmt("%.1f", ss.wall_time_s) + " s): " + reason + "; " + std::to_string(granules()) + " granules" +
      (removed.empty() ? "" : " (" + removed + ")"));
  if (ss.left_domain > 0)
    say("warning: [" + sc.name + "] " + std::to_string(ss.left_domain) + " granule" + (ss.left_domain == 1 ? "" : "s") +
        " left the domain (`domain.lo_m`, `domain.hi_m`) and were removed: through an opening, or through a wall?");
  {  // the stage's share of each engine section (this session's part of it), as the run's breakdown
    const EngineTimers& tm = eng->timers();
    const double wall_s = wall_clock() - stage_wall0;
    const std::int64_t steps = eng->steps() - std::max(ctx->stage_step0, session_step0);
    const int builds = eng->neighbours().builds - stage_builds0;
    auto pc = [&](double a, double b) { return fmt("%.1f", wall_s > 0 ? 100.0 * (a - b) / wall_s : 0.0); };
    say("  loop: neighbour " + pc(tm.neighbour, stage_tm0.neighbour) + " %, pair " + pc(tm.pair, stage_tm0.pair) +
        " %, wall " + pc(tm.wall, stage_tm0.wall) + " %, integrate " + pc(tm.integrate, stage_tm0.integrate) +
        " % of " + fmt("%.1f", wall_s) + " s; " + std::to_string(builds) + " list builds (" +
        fmt("%.1f", steps > 0 ? 1000.0 * builds / (double)steps : 0.0) + " per 1000 steps)");
  }
  stages[static_cast<std::size_t>(stage())]->end(*ctx);
  for (std::size_t w = 0; w < walls.size(); ++w) {
    Wall& wall = *eng->walls()[w];
    if (std::find(sc.walls.begin(), sc.walls.end(), ctx->wall_config_name(w)) != sc.walls.end()) {
      const std::string r = wall.motion_report();
      if (!r.empty()) say("  " + r);
    }
    wall.set_active(false, t);
  }
  if (sc.kn_n_m) stage_contact(nullptr);
  ++stage();
  st.stage_started = false;
  st.stage_wall_before = 0;
  mark_stage_clock();
}

// The current stage's removals: the totals so far less those of the stages before.
void Runner::Impl::stage_removals(StageSummary& ss) const {
  ss.left_domain = eng->removed();
  ss.struck_off = counters.struck;
  for (const StageSummary& s : st.stages) ss.left_domain -= s.left_domain, ss.struck_off -= s.struck_off;
}

// A granule whose centre is inside a wall has crossed it (too soft a contact for its speed, a wall too
// thin for the step): the run stops, naming the wall, the stage, the time and the count.
void Runner::Impl::check_crossings() const {
  const auto& ws = eng->walls();
  for (int w = 0; w < static_cast<int>(ws.size()); ++w) {
    const std::int64_t n = eng->crossed(w);
    if (n == 0) continue;
    std::string first;
    const std::int64_t i = eng->crossed_granule(w);
    const Particles& p = eng->particles();
    if (i >= 0 && static_cast<std::size_t>(i) < p.size())
      first = " (the first: granule id " + std::to_string(p.id[i]) + ", radius " + fmt("%.4g", p.radius[i]) + " m, at (" +
              fmt("%.6g", p.x[i].x) + ", " + fmt("%.6g", p.x[i].y) + ", " + fmt("%.6g", p.x[i].z) + ") m, speed " +
              fmt("%.4g", norm(p.v[i])) + " m/s)";
    throw BlowUpError("wall '" + ws[w]->name() + "' was crossed in stage '" + stage_cfg().name + "' at t = " +
                      fmt("%.6g", eng->time()) + " s: " + std::to_string(n) + " granule" +
                      (n == 1 ? " has its centre" : "s have their centres") + " inside the wall" + first +
                      ". The granule-wall contact is too soft for the impact speed (raise the pair's `kn_N_m`), "
                      "a wall moves too fast, or a mesh wall's `voxel_m` or shell is too coarse or thin");
  }
}

// ---- Outputs ---------------------------------------------------------------------------------------

void Runner::Impl::write_checkpoint() {
  std::ostringstream o(std::ios::binary);
  o.write(kCheckpointMagic, sizeof kCheckpointMagic);
  put(o, opt.case_fingerprint);
  put(o, static_cast<std::uint32_t>(inputs.size()));
  for (const InputFile& x : inputs) {
    put_str(o, x.what);
    put_str(o, x.path);
    put(o, x.hash);
  }
  put(o, static_cast<std::uint32_t>(cfg.stages.size()));
  put(o, static_cast<std::uint32_t>(cfg.sources.size()));
  put(o, static_cast<std::uint32_t>(eng->walls().size()));
  // The runner, with the wall time up to now so that a continuation adds to it
  put(o, ctx->stage);
  put(o, static_cast<char>(st.stage_started));
  put(o, ctx->stage_t0);
  put(o, ctx->stage_step0);
  put(o, st.stage_wall_before + (wall_clock() - stage_wall0));
  put(o, st.wall_before + session_wall());
  put(o, counters.inserted);
  put(o, counters.struck);
  put(o, counters.particle_steps);
  put(o, counters.bed_version);
  for (const std::mt19937_64& r : source_rng) {
    std::ostringstream rs;
    rs << r;
    put_str(o, rs.str());
  }
  put(o, static_cast<std::uint64_t>(st.stages.size()));
  for (const StageSummary& s : st.stages) put_stage(o, s);
  if (ctx->in_stage() && st.stage_started) stages[static_cast<std::size_t>(ctx->stage)]->save(o);
  put(o, static_cast<std::uint64_t>(observers.size()));
  for (std::size_t k = 0; k < observers.size(); ++k) {
    put_str(o, observer_names[k]);
    observers[k]->save(o);
  }
  eng->save(o);
  write_file_atomic(ckpt_path, seal_file(o.str()));
  for (const auto& obs : observers) obs->checkpointed(*ctx);
}

// Keep in step with summary() below (tests/app/test_dataset.cpp checks a run's metrics against it).
const std::vector<std::string>& runner_metric_patterns() {
  static const std::vector<std::string> names = {
      "critical_time_s", "contact_time_s.*", "stability_limit_s", "skin_m", "struck_off", "removed_leaving_domain",
      "granule_mass_kg", "coarse_grain", "kn_sim_N_m.*", "damping_sim_Ns_m.*", "bed_top_z_m", "kinetic_energy_J",
      "mean_coordination",
      // a servo wall's motion (ServoMotion::metrics, servo.cpp), prefixed by the wall's name
      "*_cycles_done", "*_peak_pressure_Pa", "*_peak_force_N", "*_travel_m"};
  return names;
}

RunSummary Runner::Impl::summary(bool with_current_stage) const {
  RunSummary s;
  s.version = tiledem_version();
  s.case_file = cfg.file;
  s.steps = eng->steps();
  s.simulated_time_s = eng->time();
  s.wall_time_s = st.wall_before + session_wall();
  s.particle_steps = counters.particle_steps;
  s.granules_inserted = counters.inserted;
  s.granules_removed = eng->removed() + counters.struck;
  s.granules_final = granules();
  s.threads = omp_get_max_threads();
  s.time_step_s = dt;
  s.stages = st.stages;
  if (with_current_stage && st.stage_started && ctx->in_stage()) {
    StageSummary cur;
    cur.name = stage_cfg().name;
    cur.kind = stage_cfg().kind;
    cur.start_s = ctx->stage_t0;
    cur.end_s = eng->time();
    cur.steps = eng->steps() - ctx->stage_step0;
    cur.wall_time_s = st.stage_wall_before + (stage_wall0 > 0 ? wall_clock() - stage_wall0 : 0.0);
    cur.end_reason = "not finished";
    stage_removals(cur);
    s.stages.push_back(cur);
  }
  // Results worth a glance
  // The time step's basis: pi sqrt(m_eff / k) of the stiffest spring (tangential and rolling folded
  // in) and the lightest granules; the time step is time_step.safety times it. Not a contact time.
  s.metrics["critical_time_s"] = contact_time;
  // How long a collision lasts, per pair, for its smallest granules: two of them (granule-granule,
  // m_eff = m_a m_b / (m_a + m_b), r_eff = r / 2) or one on a wall (m_eff = m, r_eff = r)
  const ContactModel& cm = base_model;
  auto is_granule = [&](int m) {
    return std::find(granule_material.begin(), granule_material.end(), m) != granule_material.end();
  };
  const double vol = 4.0 / 3.0 * M_PI * r_min * r_min * r_min;
  for (const PairConfig& pc : cfg.pairs) {
    const int a = cm.material_index(pc.a), b = cm.material_index(pc.b);
    if (a < 0 || b < 0 || !cm.has_pair(a, b) || !(is_granule(a) || is_granule(b))) continue;
    const double ma = cm.density(a) * vol, mb = cm.density(b) * vol;
    const bool both = is_granule(a) && is_granule(b);
    const double m_eff = both ? ma * mb / (ma + mb) : (is_granule(a) ? ma : mb);
    s.metrics["contact_time_s." + pc.a + "-" + pc.b] =
        cm.contact_duration(a, b, m_eff, both ? 0.5 * r_min : r_min, cfg.time_step.hertz_impact_speed_m_s);
  }
  s.metrics["stability_limit_s"] = stable_limit;
  s.metrics["skin_m"] = eng->skin();
  s.metrics["struck_off"] = static_cast<double>(counters.struck);
  s.metrics["removed_leaving_domain"] = static_cast<double>(eng->removed());
  const Particles& p = eng->particles();
  double mass = 0, top = -INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mass += p.mass(i);
    top = std::max(top, p.x[i].z + p.radius[i]);
  }
  s.metrics["granule_mass_kg"] = mass;
  add_scale_metrics(cfg, s.metrics);
  if (p.size()) {
    s.metrics["bed_top_z_m"] = top;
    s.metrics["kinetic_energy_J"] = eng->kinetic_energy();
    s.metrics["mean_coordination"] = eng->mean_coordination();
  }
  for (const auto& w : eng->walls()) w->motion_metrics(column_safe(w->name()), s.metrics);
  for (const auto& o : observers) o->metrics(*ctx, s.metrics);
  return s;
}

void Runner::Impl::finish_observers(RunResult& res) {
  for (const auto& o : observers) o->finish(*ctx, res);
}

void Runner::Impl::print_timers(double loop_wall) const {
  const EngineTimers& tm = eng->timers();
  const double sum = tm.integrate + tm.neighbour + tm.pair + tm.wall;
  auto line = [&](const char* name, double s) {
    char b[128];
    std::snprintf(b, sizeof b, "  %-10s %10.3f s  %5.1f %%", name, s, loop_wall > 0 ? 100.0 * s / loop_wall : 0.0);
    return std::string(b);
  };
  *log << "Loop time breakdown (section, wall time, % of the loop time):\n"
       << line("integrate", tm.integrate) << "\n"
       << line("neighbour", tm.neighbour) << "\n"
       << line("pair", tm.pair) << "\n"
       << line("wall", tm.wall) << "\n"
       << line("other", std::max(0.0, loop_wall - sum)) << "   (insertion, outputs, checkpoints)\n";
  if (eng->wall_queries() > 0)
    *log << "Wall candidates: " << eng->wall_queries() << " queries in the contact loop, "
         << eng->wall_queries_skipped() << " answered without a sample ("
         << fmt("%.1f", 100.0 * (double)eng->wall_queries_skipped() / (double)eng->wall_queries()) << " %); "
         << eng->build_wall_queries() << " at the list builds (every granule against every wall)\n";
}

// ---- Runner ------------------------------------------------------------------------------------------

Runner::Runner(const CaseConfig& cfg, const RunOptions& opt) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = cfg;
  m.opt = opt;
  m.log = opt.log ? opt.log : &std::cout;
  m.out = opt.out_dir.empty() ? cfg.output.dir : opt.out_dir;
  m.build();
  m.make_plugins();
  m.prepare_outputs();
}

Runner::~Runner() = default;

Engine& Runner::engine() { return *impl_->eng; }
const std::string& Runner::out_dir() const { return impl_->out; }
double Runner::time_step() const { return impl_->dt; }

RunResult Runner::run() {
  Impl& m = *impl_;
  RunResult res;
  res.out_dir = m.out;
  ProgressOptions po;
  po.out = m.opt.progress;
  po.terminal = m.opt.progress_terminal;
  po.threads = omp_get_max_threads();
  Progress progress(po);
  m.clear_line = progress.is_terminal() && m.log == &std::cout && ::isatty(STDOUT_FILENO);
  m.session_wall0 = wall_clock();
  m.mark_stage_clock();
  m.session_step0 = m.eng->steps();
  const double ps0 = m.counters.particle_steps;
  RunContext& ctx = *m.ctx;

  if (!m.restarted)
    m.say("time step " + fmt("%.4g", m.dt) + " s (critical time " + fmt("%.4g", m.contact_time) + " s, stability limit " +
          fmt("%.4g", m.stable_limit) + " s), skin " + fmt("%.4g", m.eng->skin() * 1e3) + " mm, " +
          std::to_string(m.eng->walls().size()) + " walls, output in " + m.out);
  m.bar = &progress;
  struct Detach {
    Impl& m;
    ~Detach() { m.bar = nullptr; }  // the bar lives only as long as this loop
  } detach{m};

  auto finish_loop = [&]() {
    progress.update(m.st.stage_started ? m.eng->time() - ctx.stage_t0 : 0.0, m.eng->steps(), m.granules());
    progress.finish();
    m.print_timers(m.session_wall());
  };
  // A failed run: its message kept, summary.json written with "status": "failed", every output kept.
  auto fail = [&](const std::string& message, bool blow_up) {
    finish_loop();
    res.status = RunStatus::failed;
    res.blow_up = blow_up;
    res.message = message;
    res.summary = m.summary(true);
    try {
      m.finish_observers(res);
    } catch (const std::exception& e2) {
      m.say(std::string("warning: could not finish the outputs: ") + e2.what());
    }
  };
  try {
    if (!m.restarted)
      for (const auto& o : m.observers) o->initial(ctx);
    while (ctx.in_stage()) {
      const StageConfig& sc = ctx.stage_cfg();
      Stage& stage = *m.stages[static_cast<std::size_t>(ctx.stage)];
      progress.start_stage(sc.name, sc.duration_s > 0 ? sc.duration_s : sc.max_duration_s, m.st.stage_started);
      m.stage_wall0 = wall_clock();
      if (!m.st.stage_started) m.begin_stage();
      progress.update(m.eng->time() - ctx.stage_t0, m.eng->steps(), m.granules());
      std::string reason;
      for (;;) {
        if (m.opt.interrupt_flag && *m.opt.interrupt_flag) {
          m.write_checkpoint();
          finish_loop();
          res.status = RunStatus::interrupted;
          res.message = "interrupted at t = " + fmt("%.6g", m.eng->time()) + " s; a checkpoint was written: continue "
                        "with `tiledem run " + m.cfg.file + set_args(m.opt.overrides) + " --out " + m.out + " --restart`";
          res.summary = m.summary(true);
          m.finish_observers(res);
          m.say(res.message);
          return res;
        }
        if (m.stage_done(reason)) break;
        stage.before_step(ctx);
        m.eng->step();
        m.check_crossings();
        m.counters.particle_steps += static_cast<double>(m.granules());
        bool stop = false;
        for (const auto& o : m.observers) {
          o->after_step(ctx);
          stop |= o->stop_requested();
        }
        if (stop) {
          res.status = RunStatus::stopped;
          res.summary = m.summary(true);
          return res;
        }
        progress.update(m.eng->time() - ctx.stage_t0, m.eng->steps(), m.granules());
      }
      m.end_stage(reason);
    }
    finish_loop();
    res.status = RunStatus::completed;
    res.summary = m.summary(false);
    *m.log << "particle-steps/s in this session: "
           << format_rate((m.counters.particle_steps - ps0) / std::max(1e-9, m.session_wall())) << "\n";
    m.finish_observers(res);
    m.say("results in " + m.out + ": granules.pvd and walls.pvd (open in ParaView), timeseries.csv, summary.json" +
          (res.plots.empty() ? std::string() : ", " + std::to_string(res.plots.size()) + " PNG plots"));
    if (!res.picture.empty()) m.say("picture: " + res.picture);
  } catch (const BlowUpError& e) {
    fail(e.what(), true);
  } catch (const OutputError& e) {
    fail(e.what(), false);
  } catch (const ProtocolError& e) {
    fail(e.what(), false);
  } catch (const ConfigError& e) {
    // A message that names the case file already (FILE: or FILE:LINE:) gets no second prefix
    const std::string msg = e.what();
    const bool named = msg.compare(0, m.cfg.file.size() + 1, m.cfg.file + ":") == 0;
    fail(named ? msg : m.cfg.file + ": " + msg, false);
    res.bad_input = true;
  } catch (const InterruptedError& e) {
    // Inside a step (an insertion): its state is half-done, so no checkpoint now; the last one stays
    finish_loop();
    res.status = RunStatus::interrupted;
    res.message = std::string(e.what()) + " at t = " + fmt("%.6g", m.eng->time()) +
                  " s; no checkpoint was written in the middle of the step (an earlier one, if any, is kept: "
                  "continue with `tiledem run " + m.cfg.file + set_args(m.opt.overrides) + " --out " + m.out + " --restart`)";
    res.summary = m.summary(true);
    m.finish_observers(res);
    m.say(res.message);
  }
  return res;
}

// ---- The command -------------------------------------------------------------------------------------

namespace {
volatile std::sig_atomic_t g_interrupt = 0;
extern "C" void on_interrupt(int) {
  g_interrupt = 1;
  g_interrupt_requested.store(1, std::memory_order_relaxed);  // seen by long loops (interrupt.h)
}
}  // namespace

int run_case_command(const std::string& case_path, RunOptions opt) {
  // The case: every problem at once, as file:line:col lines
  CaseConfig cfg;
  try {
    cfg = load_case(case_path, opt.overrides);  // checks that the case file is a regular file first
    opt.case_fingerprint = case_fingerprint(read_input_file(case_path, "the case file", kMaxCaseFileBytes), opt.overrides);
  } catch (const CaseError& e) {
    for (const CaseProblem& p : e.problems()) std::cerr << p.text() << "\n";
    std::cerr << "tiledem: the case file has " << e.problems().size() << " problem"
              << (e.problems().size() == 1 ? "" : "s") << "; nothing was run\n";
    return 2;
  } catch (const InputFileError& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 2;
  }

  // Ctrl-C and SIGTERM: checkpoint and stop cleanly
  g_interrupt = 0;
  g_interrupt_requested.store(0);
  opt.interrupt_flag = &g_interrupt;
  SignalScope signals(on_interrupt, SA_RESETHAND);  // a second Ctrl-C kills at once

  const std::string where = cfg.file + ": ";
  try {
    Runner runner(cfg, opt);
    RunResult r = runner.run();
    switch (r.status) {
      case RunStatus::completed:
      case RunStatus::stopped: return 0;
      case RunStatus::interrupted: return 130;
      case RunStatus::failed: {
        std::cerr << "tiledem: error: " << r.message << "\n"
                  << "tiledem: the run failed at t = " << r.summary.simulated_time_s << " s; the outputs written so far "
                  << "and summary.json (status \"failed\") are in " << r.out_dir << "\n";
        return r.bad_input ? 2 : r.blow_up ? 3 : 4;
      }
    }
    return 0;
  } catch (const CaseError& e) {
    for (const CaseProblem& p : e.problems()) std::cerr << p.text() << "\n";
    return 2;
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    // A message that names the case file already (FILE: or FILE:LINE:) gets no second prefix
    const bool named = m.compare(0, cfg.file.size() + 1, cfg.file + ":") == 0;
    std::cerr << "tiledem: error: " << (named ? "" : where) << m << "\n";
    return 2;
  } catch (const MeshError& e) {
    std::cerr << "tiledem: error: " << where << e.what() << "\n";
    return 2;
  } catch (const MotionError& e) {
    std::cerr << "tiledem: error: " << where << e.what() << "\n";
    return 2;
  } catch (const InterruptedError& e) {
    std::cerr << "tiledem: " << e.what() << "; nothing was run\n";
    return 130;
  } catch (const BlowUpError& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 3;
  } catch (const OutputError& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  } catch (const fs::filesystem_error& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << where << e.what() << "\n";
    return 2;
  }
}

}  // namespace tiledem
