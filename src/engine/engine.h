// The granular engine: granules, walls, the composed contact law, neighbour list and the
// velocity-Verlet integrator (translation and rotation), parallel with OpenMP and independent of the
// number of threads.
#pragma once
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "contact_model.h"
#include "fluid.h"
#include "neighbor.h"
#include "particles.h"
#include "wall.h"

namespace tiledem {

// A run that went wrong physically (NaN, runaway granule): the message says which granule, where, and
// the likely cause.
class BlowUpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EngineSettings {
  double dt = 0;                         // time step, s (set with Engine::set_time_step)
  double skin = 0;                       // Verlet skin, m
  Vec3 gravity{0, 0, -9.81};             // m/s^2
  double background_damping = 0;         // viscous drag F = -m gamma v on every granule, gamma in 1/s
                                         // (settling only; 0 for physics)
  // Drag and buoyancy of the interstitial gas on every granule (fluid.h; drag none: none of either),
  // evaluated with gravity at the half-step velocity
  AirConfig air;
  Vec3 domain_lo{-1, -1, -1};            // granules outside [domain_lo, domain_hi] are removed, m
  Vec3 domain_hi{1, 1, 1};
  // Let walls skip the sample of a wall candidate that provably cannot touch (Wall::query_memo; mesh
  // walls). The results are the same either way (bit for bit); off for tests that compare.
  bool skip_far_wall_samples = true;
};

// Coordination numbers of the last step.
struct CoordinationStats {
  double raw_mean = 0;       // granule-granule contacts per granule, all granules (mean_coordination)
  // Mechanical coordination number Z_m (Thornton 2000, Geotechnique 50, 43; O'Sullivan 2011, Particulate
  // Discrete Element Modelling): granules with fewer than 2 contacts (rattlers; walls counted)
  // are left out, and every contact of the others counts, granule and wall contacts alike:
  // Z_m = sum over non-rattlers of (granule + wall contacts) / their number.
  double mechanical = 0;
  std::size_t rattlers = 0;  // granules with fewer than 2 contacts, walls counted
};

// Critical time of the stiffest, lightest contact and the derived limits.
struct TimeStepInfo {
  double contact_time = 0;   // t_c = pi sqrt(m_eff / k) for the stiffest pair and lightest granules, s
  // Velocity-Verlet stability limit of the stiffest, most damped contact: 2 (sqrt(1 + zeta^2) - zeta)
  // / omega_max (2 / omega_max undamped), s
  double stable_limit = 0;
  double k_max = 0;          // N/m
  double m_eff_min = 0;      // kg
  // Largest normal damping ratio, relative to omega_max: zeta of a pair given by restitution, or
  // eta / (2 sqrt(k_max m_eff_min)) of a pair given by damping_Ns_m (dimensionless)
  double zeta_max = 0;
};

// Memory a run of `granules` granules needs, bytes: the per-granule arrays of Particles and of the
// engine (the list-build positions, wall candidates, the CSR row) with room for vector growth (1.5 x,
// the mean between a vector just grown and one about to grow), and
// `pairs_per_granule` neighbour-list pairs each with `hist_size` history doubles, twice (the list and
// the scratch copy its rebuild carries history through). The distance fields are not included.
double estimate_engine_memory_bytes(double granules, int hist_size, double pairs_per_granule);

struct EngineTimers {
  double integrate = 0, neighbour = 0, pair = 0, wall = 0;  // s, wall-clock
};

class Engine {
 public:
  Engine(ContactModel model, const EngineSettings& s);

  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  const ContactModel& model() const { return model_; }
  // Change pair coefficients during a run (protocol sweeps, soft settling). Call set_time_step
  // afterwards: the stability limit depends on them.
  void set_pair_coeffs(int mat_a, int mat_b, const PairCoeffs& c) { model_.set_pair(mat_a, mat_b, c); }
  void set_gravity(const Vec3& g) { s_.gravity = g; air_ = AirForce(s_.air, g); }
  void set_background_damping(double gamma_per_s) { s_.background_damping = gamma_per_s; }
  // Add a wall; returns its index. Walls are queried with the granule-wall pair of materials.
  int add_wall(std::unique_ptr<Wall> w);
  std::vector<std::unique_ptr<Wall>>& walls() { return walls_; }
  const std::vector<std::unique_ptr<Wall>>& walls() const { return walls_; }
  // Add a granule of material `mat` (density from the material table), radius m, position m.
  std::size_t add_granule(const Vec3& x, double r, int mat, int size_class = 0);
  // Tell the engine granules were added, removed or moved by hand: the list is rebuilt next step.
  void invalidate() { dirty_ = true; }

  // Time step. `time_step_info` analyses the stiffest pair present; set_time_step refuses a dt above
  // the stability limit with a message giving the limit.
  TimeStepInfo time_step_info() const;
  // The same for granules of radius >= r_min (m) and mass >= m_min (kg), before any are inserted.
  // Hertz stiffness is taken at `impact_speed` (m/s).
  static TimeStepInfo time_step_info(const ContactModel& m, double r_min, double m_min, double impact_speed);
  void set_hertz_impact_speed(double v) { impact_speed_ = v; }
  // Set the time step (s), checked against `limit`: the caller's analysis, e.g. the static
  // time_step_info from the sieve before any granule exists. Throws ConfigError giving the limit.
  void set_time_step(double dt, const TimeStepInfo& limit);
  // The same, checked against the granules and pairs present now.
  void set_time_step(double dt) { set_time_step(dt, time_step_info()); }
  double dt() const { return s_.dt; }
  double time() const { return time_; }
  void set_time(double t) { time_ = t; }
  std::int64_t steps() const { return steps_; }

  // Advance n steps.
  void run(std::int64_t n);
  void step();

  // Diagnostics (full-step velocities).
  double kinetic_energy() const;              // translational + rotational, J
  double mean_coordination() const;           // granule-granule contacts per granule (walls not counted)
  CoordinationStats coordination() const;     // raw mean and mechanical coordination number
  std::int64_t removed() const { return removed_; }
  // Granules whose centre was inside wall w at the last step: past a plane's, a cylinder's or a closed
  // mesh's surface, or within half the thickness of a shell's mid-surface (gap < -radius). A granule
  // there has crossed, or is crossing, the wall. Counted from the gaps the wall contacts compute
  // (no extra query; a centre deeper than a mesh field's interior band is not seen), summed over
  // chunks in order (thread-count independent). `crossed_granule` is the index (into particles()) of
  // the first such granule, -1 when none.
  std::int64_t crossed(int w) const { return w < (int)crossed_.size() ? crossed_[w] : 0; }
  std::int64_t crossed_granule(int w) const { return w < (int)crossed_first_.size() ? crossed_first_[w] : -1; }
  std::size_t contacts() const { return touching_; }  // touching granule pairs at the last step
  // Wall-candidate queries of the contact loop since the engine was made, and how many of them the
  // walls answered without sampling their shape (Wall::query_memo).
  std::int64_t wall_queries() const { return wall_queries_; }
  std::int64_t wall_queries_skipped() const { return wall_skipped_; }
  // The list builds' candidate queries (every granule against every wall, none skipped).
  std::int64_t build_wall_queries() const { return build_queries_; }
  std::size_t memory_bytes() const;
  const EngineTimers& timers() const { return timers_; }
  const NeighbourList& neighbours() const { return nl_; }
  const EngineSettings& settings() const { return s_; }
  double skin() const { return s_.skin; }

  // Whole dynamic state (granules, neighbour list and contact histories, granule-wall histories, wall
  // poses and forces, time, counters), binary. load() expects an engine built from the same case
  // (same materials and walls, in the same order) and continues bit-identically.
  void save(std::ostream& out) const;
  void load(std::istream& in);

  // Remove granules whose flag is set (e.g. strike-off); keeps contact histories of the rest.
  std::size_t remove_granules(const std::vector<char>& flag);

 private:
  void rebuild();
  // What integrate_first measures of the displacements u since the last list build, m.
  struct Displacements {
    double max2 = 0;       // max |u|^2, m^2
    bool outside = false;  // a granule is outside the domain
  };
  void integrate_first(Displacements& out);
  bool rebuild_needed(const Displacements& d) const;
  bool bounds_exceed_skin(double dmax, const Vec3& lo, const Vec3& hi) const;
  void displacement_box(Vec3& lo, Vec3& hi) const;
  void update_build_box();
  void pair_forces();
  void wall_forces_and_kick();
  template <class K> void pair_forces_t();
  template <class K> void wall_forces_t();
  void final_kick();
  void update_wall_candidates();
  void check_blowup();

  ContactModel model_;
  EngineSettings s_;
  AirForce air_;  // the gas's force, from s_.air and s_.gravity
  Particles p_;
  std::vector<std::unique_ptr<Wall>> walls_;
  NeighbourList nl_;
  struct F3 { float x, y, z; };
  // Per thread: force, torque and contact count that one slab's rows give the next slab's granules,
  // two slabs' worth (the one being filled, the one waiting to be added): see pair_forces_t.
  struct SlabBuffers {
    std::vector<Vec3> f[2], t[2];
    std::vector<std::int32_t> z[2];
  };
  std::vector<SlabBuffers> slab_bufs_;
  std::vector<F3> x_build_;                     // positions at the last list build
  std::vector<RigidState> wall_build_;          // wall poses at the last list build
  Vec3 xb_lo_, xb_hi_;                          // bounding box of x_build_, m
  double domain_margin_ = 0;                    // least distance of x_build_ to the domain's faces, m
  std::vector<std::int32_t> wall_row_, wall_cand_;  // CSR: candidate walls of each granule
  std::vector<WallMemo> wall_memo_;             // per candidate: what its last query left (query_memo)
  bool wall_memo_stale_ = true;                 // the candidates changed: start the memos afresh
  // Granule-wall contact history, in fixed chunks of granules (deterministic, thread-count free).
  struct WallContacts {
    std::vector<std::int32_t> granule;
    std::vector<std::int32_t> wall;
    std::vector<double> hist;
    std::vector<Vec3> force, torque;            // per wall, this chunk's sum on the walls
    std::vector<std::int32_t> crossed;          // per wall, granules of this chunk with the centre inside it
    std::vector<std::int32_t> crossed_first;    // per wall, the first of them (-1: none)
    void clear() { granule.clear(); wall.clear(); hist.clear(); }
  };
  std::vector<WallContacts> wc_cur_, wc_prev_;
  void remap_wall_contacts(const std::vector<std::int64_t>& old_to_new);
  static constexpr int kChunk = 2048;
  // Below this many granules the loops run on one thread: forking costs more than it saves (and the
  // results are the same either way).
  static constexpr std::size_t kParallelMin = 1024;

  double time_ = 0;
  double impact_speed_ = 1.0;
  std::int64_t next_id_ = 0;
  std::int64_t steps_ = 0;
  std::int64_t removed_ = 0;
  std::vector<std::int64_t> crossed_, crossed_first_;  // per wall, at the last step (see crossed())
  std::size_t touching_ = 0;
  std::int64_t wall_queries_ = 0, wall_skipped_ = 0, build_queries_ = 0;
  bool dirty_ = true;
  int single_granule_material_ = -1;  // the material of every granule, or -1 (set at list builds)
  EngineTimers timers_;
};

// A bound (m) on how far a granule moved in a wall's body frame since the neighbour-list build, in
// the norm the wall's gap is 1-Lipschitz in (Engine::rebuild_needed): the granules' displacements u
// have |u| <= dmax (m) and lie in the box [lo, hi] (m); the wall translated by a (m) and turned by
// theta (rad) since the build; lever (m): the farthest build position from the wall's build pivot.
// per_axis: the L1 norm (a mesh wall, Wall::gap_lipschitz_per_axis), exact when axis_aligned (the
// body frame's axes are the world's: theta 0, build orientation the identity), else sqrt(3) times the
// Euclidean bound; otherwise the Euclidean norm: min(dmax + |a|, the box's farthest corner from a)
// + theta lever.
double wall_motion_bound(double dmax, const Vec3& lo, const Vec3& hi, const Vec3& a, double theta, double lever,
                         bool axis_aligned, bool per_axis);

}  // namespace tiledem
