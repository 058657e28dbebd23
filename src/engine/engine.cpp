#include "engine.h"
#include "format.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <omp.h>

namespace tiledem {

namespace {

std::string vec_str(const Vec3& v) {
  char b[128];
  std::snprintf(b, sizeof b, "(%.6g, %.6g, %.6g)", v.x, v.y, v.z);
  return b;
}

}  // namespace

Engine::Engine(ContactModel model, const EngineSettings& s)
    : model_(std::move(model)), s_(s), air_(s.air, s.gravity) {
  if (!(s_.skin > 0)) throw ConfigError("neighbour skin must be > 0 m");
  const AirConfig& a = s_.air;
  if (a.drag != DragLaw::none &&
      !(a.viscosity_pa_s > 0 && std::isfinite(a.viscosity_pa_s) && a.density_kg_m3 >= 0 && std::isfinite(a.density_kg_m3) &&
        a.drag_correction > 0 && std::isfinite(a.drag_correction) && a.coarse_grain >= 1 && std::isfinite(a.coarse_grain)))
    throw ConfigError("air: viscosity must be > 0 Pa s, density >= 0 kg/m^3, drag_correction > 0 and coarse_grain >= 1 (got " +
                      fmt("%g", a.viscosity_pa_s) + ", " + fmt("%g", a.density_kg_m3) + ", " + fmt("%g", a.drag_correction) +
                      ", " + fmt("%g", a.coarse_grain) + ")");
}

int Engine::add_wall(std::unique_ptr<Wall> w) {
  if (!w) throw ConfigError("add_wall: null wall");
  if (w->material() < 0 || w->material() >= model_.material_count())
    throw ConfigError("wall '" + w->name() + "': unknown material index");
  w->set_time(time_);
  walls_.push_back(std::move(w));
  dirty_ = true;
  return (int)walls_.size() - 1;
}

std::size_t Engine::add_granule(const Vec3& x, double r, int mat, int cls) {
  static_assert(sizeof(std::int64_t) == 8, "");
  std::int64_t tag = next_id_++;
  std::size_t i = p_.add(x, r, model_.density(mat), mat, cls, tag);
  // Start with the gravity force (and the gas's on a granule at rest) so that the first half kick is
  // right for a free granule; one inserted with a velocity gets the drag at that velocity from its
  // first full step on (an error of dt / (2 tau_p) in that one half kick)
  p_.f[i] = s_.gravity * p_.mass(i);
  if (air_.on()) p_.f[i] += air_(r, p_.v[i]);
  dirty_ = true;
  return i;
}

// ---- Time step ---------------------------------------------------------------------------------

TimeStepInfo Engine::time_step_info(const ContactModel& m, double r_min, double m_min, double impact_speed) {
  TimeStepInfo info;
  for (int a = 0; a < m.material_count(); ++a) info.k_max = std::max(info.k_max, m.max_stiffness(a, r_min, m_min, impact_speed));
  info.m_eff_min = 0.5 * m_min;
  if (info.k_max <= 0 || !(info.m_eff_min > 0)) return info;
  double w = std::sqrt(info.k_max / info.m_eff_min);
  // The damping ratio relative to omega_max: the worst case combines the largest damping rate c / m
  // with the largest omega (both grow as m_eff falls), so zeta = (c / m_eff)_max / (2 omega_max)
  for (int a = 0; a < m.material_count(); ++a)
    for (int b = 0; b < m.material_count(); ++b) {
      if (!m.has_pair(a, b)) continue;
      const PairCoeffs& c = m.coeffs(a, b);
      const double z = c.eta_n >= 0 ? c.eta_n / (2.0 * std::sqrt(info.k_max * info.m_eff_min)) : c.zeta;
      info.zeta_max = std::max(info.zeta_max, z);
    }
  info.contact_time = M_PI / w;
  // Velocity Verlet with the damping force on the half-step velocity (the engine's scheme, as
  // ContactModel::discrete_restitution writes it), for x'' = -omega^2 x - 2 zeta omega x' with
  // h = omega dt, maps (x, v_half) by A = [[1 - h^2, h (1 - 2 zeta h)], [-h, 1 - 2 zeta h]]:
  // trace 2 - h^2 - 2 zeta h, determinant 1 - 2 zeta h. The Jury conditions |det| < 1 and
  // 1 + trace + det > 0 give h < 1 / zeta and h^2 + 4 zeta h < 4, i.e.
  //   omega dt < 2 (sqrt(1 + zeta^2) - zeta)  for every zeta >= 0
  // (the second is the stricter): the critical step of the central-difference method with damping
  // (Belytschko, Liu & Moran 2000, Nonlinear Finite Elements for Continua and Structures, section 6.3).
  // For zeta >> 1 it tends to dt < 1 / (zeta omega) = 2 m_eff / eta: the dashpot's own explicit limit.
  // tests/engine/test_impact.cpp checks it against a damped head-on impact on both sides of the limit.
  const double z = info.zeta_max;
  info.stable_limit = 2.0 / w * (std::sqrt(1 + z * z) - z);
  return info;
}

TimeStepInfo Engine::time_step_info() const {
  double rmin = std::numeric_limits<double>::max(), mmin = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    rmin = std::min(rmin, p_.radius[i]);
    if (p_.inv_mass[i] > 0) mmin = std::min(mmin, 1.0 / p_.inv_mass[i]);
  }
  if (p_.size() == 0) return {};
  return time_step_info(model_, rmin, mmin, impact_speed_);
}

void Engine::set_time_step(double dt, const TimeStepInfo& info) {
  if (!(dt > 0)) throw ConfigError("time step must be > 0 s (got " + fmt("%g", dt) + ")");
  if (info.stable_limit > 0 && dt > info.stable_limit)
    throw ConfigError("dt = " + fmt("%.4g", dt) + " s is above the stability limit " +
                      fmt("%.4g", info.stable_limit) + " s of the stiffest contact (k = " +
                      fmt("%.4g", info.k_max) + " N/m, m_eff = " + fmt("%.4g", info.m_eff_min) +
                      " kg, damping ratio " + fmt("%.4g", info.zeta_max) + "); the contact time is " +
                      fmt("%.4g", info.contact_time) + " s: use dt <= " +
                      (info.zeta_max > 0.5 ? "the stability limit / 2 = " + fmt("%.4g", info.stable_limit / 2)
                                           : "t_c / 20 = " + fmt("%.4g", info.contact_time / 20)) +
                      " s" + (info.zeta_max > 1 ? ", or less damping (damping_Ns_m)" : ""));
  s_.dt = dt;
  model_.set_time_step(dt, info.m_eff_min);  // damping corrected for the discrete collision
}

// ---- Stepping ----------------------------------------------------------------------------------

void Engine::run(std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k) step();
}

void Engine::step() {
  if (!(s_.dt > 0)) throw ConfigError("no time step set");
  double t0 = omp_get_wtime();
  Displacements d;
  integrate_first(d);
  time_ += s_.dt;
  ++steps_;
  for (auto& w : walls_) w->set_time(time_);
  double t1 = omp_get_wtime();
  timers_.integrate += t1 - t0;
  // Rebuild when a pair or a granule-wall contact the lists do not hold could have formed since the
  // build (NaN positions fail the comparisons and trigger the blow-up check). See rebuild_needed().
  if (dirty_ || rebuild_needed(d)) rebuild();
  double t2 = omp_get_wtime();
  timers_.neighbour += t2 - t1;
  pair_forces();
  double t3 = omp_get_wtime();
  timers_.pair += t3 - t2;
  wall_forces_and_kick();
  timers_.wall += omp_get_wtime() - t3;
}

// The lists hold every granule pair whose gap was at most skin + range at the build, and every
// granule-wall pair whose gap was at most skin + range. Gaps are 1-Lipschitz in the positions, so:
//
// Pairs. A pair not listed touches now only if |u_i - u_j| > skin, u the displacements since the
// build. Both u_i and u_j lie in the bounding box of all displacements, so |u_i - u_j| <= its
// diagonal; and |u_i - u_j| <= |u_i| + |u_j| <= 2 d_max. The lists stay while min(2 d_max, diagonal)
// <= skin. The diagonal makes a rigid translation of the whole bed free (a feed shoe carrying its
// charge), and halves the bound where a stream falls onto a bed at rest (displacements from 0 to
// the stream's); 2 d_max is the smaller when displacements point every way (sqrt(3) at most).
//
// The domain. A granule outside it forces a rebuild, which removes it (a rigid fall out of the
// domain moves no pair, so the pair bound alone would never rebuild): integrate_first reports
// d_max and the box's upper corner infinite then.
//
// Walls. Wall w moved rigidly since the build: x -> R (x - p_b) + p, p - p_b = a_w, rotation angle
// theta_w. Its gap at a granule now equals its build-time gap at the granule's position mapped back,
// T^-1(x_b + u) = x_b + (R^T - I)(x_b - p_b) + R^T (u - a_w), at most theta_w |x_b - p_b| + |u - a_w|
// from x_b. |u - a_w| <= min(d_max + |a_w|, the bounding box's farthest corner from a_w) (0 for a
// charge that travels with its wall), and |x_b - p_b| <= the farthest corner of the bounding box of
// the build positions from p_b (the lever: the granules', not the domain's). The lists stay while
// that sum is at most skin for every wall. A mesh wall's gap (the trilinear sample of exact voxel
// distances) is 1-Lipschitz per body-frame axis, not in the Euclidean norm: inside a concave corner
// the cell with voxel values min(i, j, k) h samples h x y z, slope sqrt(3) along the diagonal. For it
// the bound is on |the body-frame move|_1 (wall_motion_bound).
//
// The bounds are tried first with the cube [-d_max, d_max]^3 for the box (it holds every u; the pair
// bound is then 2 d_max), and only if that fails with the measured box (a second pass over the
// granules, made on the few steps that need it).
bool Engine::rebuild_needed(const Displacements& d) const {
  if (d.outside || !(d.max2 <= 1e300)) return true;
  const double dmax = std::sqrt(d.max2);
  if (!bounds_exceed_skin(dmax, Vec3{-dmax, -dmax, -dmax}, Vec3{dmax, dmax, dmax})) return false;
  if (x_build_.size() != p_.size() || p_.size() == 0) return true;
  Vec3 lo, hi;
  displacement_box(lo, hi);
  return bounds_exceed_skin(dmax, lo, hi);
}

void Engine::displacement_box(Vec3& lo, Vec3& hi) const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const std::int64_t n = (std::int64_t)p_.size();
  const Vec3* x = p_.x.data();
  const F3* xb = x_build_.data();
  double lx = inf, ly = inf, lz = inf, hx = -inf, hy = -inf, hz = -inf;
#pragma omp parallel for schedule(static) reduction(max : hx, hy, hz) reduction(min : lx, ly, lz) if (p_.size() >= kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    const double dx = x[i].x - xb[i].x, dy = x[i].y - xb[i].y, dz = x[i].z - xb[i].z;
    lx = std::min(lx, dx), ly = std::min(ly, dy), lz = std::min(lz, dz);
    hx = std::max(hx, dx), hy = std::max(hy, dy), hz = std::max(hz, dz);
  }
  lo = {lx, ly, lz}, hi = {hx, hy, hz};
}

bool Engine::bounds_exceed_skin(double dmax, const Vec3& lo, const Vec3& hi) const {
  const double skin = s_.skin;
  const double diag = norm(hi - lo);
  if (!(std::min(2 * dmax, diag) <= skin)) return true;
  for (std::size_t k = 0; k < walls_.size() && k < wall_build_.size(); ++k) {
    const RigidState& now = walls_[k]->state();
    const RigidState& b = wall_build_[k];
    const Vec3 a = now.position - b.position;
    const double theta = (now.orientation * b.orientation.conjugate()).angle();
    double lever = 0;
    if (theta > 0) {
      Vec3 far;
      for (int c = 0; c < 3; ++c)
        far[c] = std::max(std::fabs(xb_lo_[c] - b.position[c]), std::fabs(xb_hi_[c] - b.position[c]));
      lever = norm(far);
    }
    const bool aligned = theta == 0 && b.orientation.w == 1 && b.orientation.x == 0 && b.orientation.y == 0 &&
                         b.orientation.z == 0;
    if (!(wall_motion_bound(dmax, lo, hi, a, theta, lever, aligned, walls_[k]->gap_lipschitz_per_axis()) <= skin))
      return true;
  }
  return false;
}

double wall_motion_bound(double dmax, const Vec3& lo, const Vec3& hi, const Vec3& a, double theta, double lever,
                         bool axis_aligned, bool per_axis) {
  Vec3 corner;
  for (int c = 0; c < 3; ++c) corner[c] = std::max(std::fabs(lo[c] - a[c]), std::fabs(hi[c] - a[c]));
  if (per_axis && axis_aligned) {
    // The body frame's axes are the world's: the body-frame move is u - a, |u - a|_1 <= |u|_1 + |a|_1
    // <= sqrt(3) d_max + |a|_1, and <= the L1 norm of the farthest corner
    const double l1a = std::fabs(a.x) + std::fabs(a.y) + std::fabs(a.z);
    return std::min(std::sqrt(3.0) * dmax + l1a, corner.x + corner.y + corner.z);
  }
  const double euclid = std::min(dmax + norm(a), norm(corner)) + theta * lever;
  return per_axis ? std::sqrt(3.0) * euclid : euclid;  // |v|_1 <= sqrt(3) |v|_2
}

void Engine::integrate_first(Displacements& out) {
  const std::int64_t n = (std::int64_t)p_.size();
  const double dt = s_.dt, hdt = 0.5 * s_.dt;
  const Vec3 g = s_.gravity;
  const double gamma = s_.background_damping;
  const AirForce air = air_;
  const bool air_on = air.on();
  const double* rad = p_.radius.data();
  Vec3* x = p_.x.data(); Vec3* v = p_.v.data(); Vec3* w = p_.w.data();
  Vec3* f = p_.f.data(); Vec3* t = p_.t.data();
  const double* im = p_.inv_mass.data(); const double* ii = p_.inv_inertia.data();
  std::int32_t* z = p_.coordination.data();
  std::int32_t* zw = p_.wall_contacts.data();
  const F3* xb = x_build_.data();
  const bool have_build = x_build_.size() == p_.size();
  // max |u|^2 of the displacements u since the build: a max reduction, exact and so independent of
  // the number of threads. Their per-component box is measured only where the bound needs it
  // (rebuild_needed): six more reductions here cost 5 % of the pour benchmark's step.
  constexpr double inf = std::numeric_limits<double>::infinity();
  double m2 = 0;
#pragma omp parallel for schedule(static) reduction(max : m2) if (p_.size() >= kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    // Half kick and drift (velocity Verlet)
    v[i] += (hdt * im[i]) * f[i];
    w[i] += (hdt * ii[i]) * t[i];
    x[i] += dt * v[i];
    // Reset forces to gravity (and the optional background drag) for the coming force pass, and add
    // the gas's drag and buoyancy (fluid.h), all at the half-step velocity v(n+1/2)
    f[i] = im[i] > 0 ? (g - gamma * v[i]) / im[i] : Vec3{};
    if (air_on && im[i] > 0) f[i] += air(rad[i], v[i]);
    t[i] = Vec3{};
    z[i] = 0;
    zw[i] = 0;
    if (have_build) {
      double dx = x[i].x - xb[i].x, dy = x[i].y - xb[i].y, dz = x[i].z - xb[i].z;
      double d2 = dx * dx + dy * dy + dz * dz;
      if (!(d2 <= 1e300)) d2 = inf;  // NaN: fails every bound
      m2 = std::max(m2, d2);
    }
  }
  out.max2 = m2;
  out.outside = false;
  // Whether a granule is outside the domain (rebuild() removes it: lost granules are found at the
  // rebuild, as LAMMPS finds lost atoms at reneighbouring, so one outside forces a rebuild). Every
  // build position lies at least domain_margin_ inside the domain, so none can have left while
  // d_max <= domain_margin_: the scan runs only past that (a test inside the loop above cost 7 % of
  // the pour benchmark's step)
  if (!have_build || !(std::sqrt(m2) <= domain_margin_)) {
    const Vec3 dlo = s_.domain_lo, dhi = s_.domain_hi;
    int outside = 0;
#pragma omp parallel for schedule(static) reduction(max : outside) if (p_.size() >= kParallelMin)
    for (std::int64_t i = 0; i < n; ++i) {
      const Vec3& q = x[i];
      if (!(q.x >= dlo.x && q.x <= dhi.x && q.y >= dlo.y && q.y <= dhi.y && q.z >= dlo.z && q.z <= dhi.z)) outside = 1;
    }
    out.outside = outside != 0;
  }
}

void Engine::check_blowup() {
  const double dt = s_.dt;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec3& x = p_.x[i];
    const Vec3& v = p_.v[i];
    bool finite = std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z) && std::isfinite(v.x) &&
                  std::isfinite(v.y) && std::isfinite(v.z);
    double step_travel = norm(v) * dt;
    if (finite && step_travel <= 0.5 * p_.radius[i]) continue;
    TimeStepInfo info = time_step_info();
    std::ostringstream m;
    m << "the run is unstable at t = " << time_ << " s (step " << steps_ << "): granule id " << p_.id[i]
      << " (radius " << p_.radius[i] << " m) at " << vec_str(x) << " m has velocity " << vec_str(v) << " m/s";
    if (finite) m << ", " << step_travel << " m per step, more than half its radius";
    else m << " (not a number)";
    m << ". Likely cause: the time step dt = " << dt << " s is too large for the contact stiffness (contact time "
      << info.contact_time << " s, k_max = " << info.k_max << " N/m; keep dt <= t_c / 20 = "
      << info.contact_time / 20 << " s), or a wall moves too fast into the bed.";
    throw BlowUpError(m.str());
  }
}

void Engine::rebuild() {
  check_blowup();
  // Remove granules that left the domain
  std::vector<char> out(p_.size(), 0);
  std::size_t nout = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec3& x = p_.x[i];
    bool inside = x.x >= s_.domain_lo.x && x.x <= s_.domain_hi.x && x.y >= s_.domain_lo.y &&
                  x.y <= s_.domain_hi.y && x.z >= s_.domain_lo.z && x.z <= s_.domain_hi.z;
    if (!inside) out[i] = 1, ++nout;
  }
  if (nout) {
    remove_granules(out);
    removed_ += (std::int64_t)nout;
  }
  // Sort and build the list; carry the granule-wall history through the permutation
  std::vector<std::int32_t> perm;
  nl_.build(p_, s_.skin + model_.range(), model_.history_size(), perm);
  std::vector<std::int64_t> old_to_new(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k) old_to_new[perm[k]] = (std::int64_t)k;
  remap_wall_contacts(old_to_new);
  x_build_.resize(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) x_build_[i] = {(float)p_.x[i].x, (float)p_.x[i].y, (float)p_.x[i].z};
  update_build_box();
  wall_build_.clear();
  for (auto& w : walls_) wall_build_.push_back(w->state());
  update_wall_candidates();
  single_granule_material_ = p_.size() ? p_.material[0] : -1;
  for (std::int32_t m : p_.material)
    if (m != single_granule_material_) { single_granule_material_ = -1; break; }
  dirty_ = false;
}

void Engine::update_build_box() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  xb_lo_ = {inf, inf, inf}, xb_hi_ = {-inf, -inf, -inf};
  for (const F3& q : x_build_) {
    xb_lo_ = {std::min(xb_lo_.x, (double)q.x), std::min(xb_lo_.y, (double)q.y), std::min(xb_lo_.z, (double)q.z)};
    xb_hi_ = {std::max(xb_hi_.x, (double)q.x), std::max(xb_hi_.y, (double)q.y), std::max(xb_hi_.z, (double)q.z)};
  }
  if (x_build_.empty()) xb_lo_ = xb_hi_ = Vec3{};
  // The smallest distance of a build position to a face of the domain (the box of the build
  // positions against the domain's faces); negative if rounding to float put one outside, so that
  // the scan in integrate_first always runs then
  const Vec3 lo = s_.domain_lo, hi = s_.domain_hi;
  domain_margin_ = x_build_.empty() ? inf
                                    : std::min({xb_lo_.x - lo.x, xb_lo_.y - lo.y, xb_lo_.z - lo.z, hi.x - xb_hi_.x,
                                                hi.y - xb_hi_.y, hi.z - xb_hi_.z});
}

std::size_t Engine::remove_granules(const std::vector<char>& flag) {
  std::size_t count = 0;
  for (char c : flag) count += c != 0;
  if (count == 0) return 0;
  std::vector<std::int64_t> map = p_.remove_flagged(flag);
  nl_.remap(map);
  remap_wall_contacts(map);
  dirty_ = true;
  return count;
}

void Engine::remap_wall_contacts(const std::vector<std::int64_t>& map) {
  // Flatten, map to new indices, sort by (granule, wall), redistribute by chunk
  const int H = model_.history_size();
  struct Rec { std::int32_t g, w; std::size_t c, k; };
  std::vector<Rec> recs;
  for (std::size_t c = 0; c < wc_prev_.size(); ++c)
    for (std::size_t k = 0; k < wc_prev_[c].granule.size(); ++k) {
      std::int64_t g = map[wc_prev_[c].granule[k]];
      if (g >= 0) recs.push_back({(std::int32_t)g, wc_prev_[c].wall[k], c, k});
    }
  std::sort(recs.begin(), recs.end(), [](const Rec& a, const Rec& b) { return a.g != b.g ? a.g < b.g : a.w < b.w; });
  std::size_t nchunk = (p_.size() + kChunk - 1) / kChunk;
  std::vector<WallContacts> next(nchunk);
  for (const Rec& r : recs) {
    WallContacts& d = next[r.g / kChunk];
    d.granule.push_back(r.g);
    d.wall.push_back(r.w);
    const double* h = &wc_prev_[r.c].hist[r.k * H];
    d.hist.insert(d.hist.end(), h, h + H);
  }
  wc_prev_.swap(next);
  wc_cur_.resize(nchunk);
}

void Engine::update_wall_candidates() {
  const std::int64_t n = (std::int64_t)p_.size();
  const double range = s_.skin + model_.range();
  const int nw = (int)walls_.size();
  wall_row_.assign(n + 1, 0);
  wall_memo_stale_ = true;
  // Up to 64 walls: one query per granule and wall, the hits kept as a bit mask (a mesh wall's query
  // is a distance-field lookup, the dearest part of a list build in a die); more walls: two passes,
  // one to count and one to fill.
  std::vector<std::uint64_t> hits(nw <= 64 ? n : 0);
#pragma omp parallel for schedule(static) if (p_.size() >= kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    SurfacePoint sp;
    int c = 0;
    std::uint64_t h = 0;
    for (int w = 0; w < nw; ++w)
      if (walls_[w]->query(p_.x[i], p_.radius[i], range, sp)) {
        ++c;
        if (nw <= 64) h |= std::uint64_t(1) << w;
      }
    wall_row_[i + 1] = c;
    if (nw <= 64) hits[i] = h;
  }
  build_queries_ += n * nw;
  for (std::int64_t i = 0; i < n; ++i) wall_row_[i + 1] += wall_row_[i];
  wall_cand_.resize(wall_row_[n]);
#pragma omp parallel for schedule(static) if (p_.size() >= kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    std::int32_t k = wall_row_[i];
    if (nw <= 64) {
      for (std::uint64_t h = hits[i]; h; h &= h - 1) wall_cand_[k++] = __builtin_ctzll(h);
      continue;
    }
    SurfacePoint sp;
    for (int w = 0; w < nw; ++w)
      if (walls_[w]->query(p_.x[i], p_.radius[i], range, sp)) wall_cand_[k++] = w;
  }
}

// ---- Forces ------------------------------------------------------------------------------------

void Engine::pair_forces() {
  dispatch_contact_law(model_.law(), [&](auto k) { this->pair_forces_t<decltype(k)>(); });
}

void Engine::wall_forces_and_kick() {
  dispatch_contact_law(model_.law(), [&](auto k) { this->wall_forces_t<decltype(k)>(); });
}

template <class K>
void Engine::pair_forces_t() {
  constexpr int H = K::history;
  const Vec3* X = p_.x.data(); const Vec3* V = p_.v.data(); const Vec3* W = p_.w.data();
  Vec3* F = p_.f.data(); Vec3* T = p_.t.data();
  const double* R = p_.radius.data(); const double* IM = p_.inv_mass.data();
  const std::int32_t* M = p_.material.data();
  std::int32_t* Z = p_.coordination.data();
  const std::int32_t* row = nl_.row.data(); const std::int32_t* nbr = nl_.nbr.data();
  double* hist = nl_.hist.data();
  const std::int32_t* slab = nl_.slab.data();
  const int nslab = (int)nl_.slab.size() - 1;
  const double dt = s_.dt;
  // One granule material (the usual case): its pair coefficients are loaded once
  const bool one_material = single_granule_material_ >= 0;
  const PairCoeffs c0 = one_material ? model_.coeffs(single_granule_material_, single_granule_material_) : PairCoeffs{};
  // Two accumulators per granule (see neighbor.h): the rows of slab s add to their own slab's
  // granules in F, T, Z and to slab s+1's granules in a buffer of the thread. No two slabs write the
  // same accumulator, so all slabs run at once, with no barrier between them, each thread on a run
  // of consecutive slabs. A thread keeps two slab-sized buffers: the terms its previous slab gave
  // this one, and the terms this one gives the next. They stay in cache (a whole-bed array of them
  // would be streamed through memory every step). A slab's sums are complete once its own rows and
  // the previous slab's are done: the thread that did both adds the buffer at once; a thread's
  // last buffer is added to the next thread's first slab after the loop. Every accumulator receives
  // its terms in list order and the buffer comes last: the sums are the same for any number of
  // threads.
  std::int32_t widest = 0;
  for (int q = 0; q < nslab; ++q) widest = std::max(widest, slab[q + 1] - slab[q]);
  const bool parallel = p_.size() >= kParallelMin;
  slab_bufs_.resize(parallel ? std::max(1, omp_get_max_threads()) : 1);
  std::size_t touching = 0;
#pragma omp parallel reduction(+ : touching) if (parallel)
  {
    SlabBuffers& bufs = slab_bufs_[omp_get_thread_num()];
    for (auto* b : {&bufs.f[0], &bufs.f[1], &bufs.t[0], &bufs.t[1]}) b->resize(widest);
    for (auto* b : {&bufs.z[0], &bufs.z[1]}) b->resize(widest);
    int in = 0;     // bufs.*[in]: what slab `done` gave slab done + 1
    int done = -1;  // the last slab this thread processed (-1: none)
    auto add_buffer = [&](int q, int b) {  // slab q gets the terms in buffer b
      const std::int32_t g0 = slab[q];
      for (std::int32_t g = g0; g < slab[q + 1]; ++g) {
        F[g] += bufs.f[b][g - g0];
        T[g] += bufs.t[b][g - g0];
        Z[g] += bufs.z[b][g - g0];
      }
    };
#pragma omp for schedule(static)
    for (int s = 0; s < nslab; ++s) {
      const int out = in ^ 1;
      const std::int32_t own_end = slab[s + 1];
      const std::int32_t next_end = s + 1 < nslab ? slab[s + 2] : slab[s + 1];
      Vec3* FB = bufs.f[out].data();  // FB[j - own_end] for the partners own_end <= j < next_end
      Vec3* TB = bufs.t[out].data();
      std::int32_t* ZB = bufs.z[out].data();
      for (std::int32_t g = 0; g < next_end - own_end; ++g) FB[g] = Vec3{}, TB[g] = Vec3{}, ZB[g] = 0;
      for (std::int32_t i = slab[s]; i < slab[s + 1]; ++i) {
        const Vec3 xi = X[i], vi = V[i], wi = W[i];
        const double ri = R[i], imi = IM[i];
        Vec3 fi, ti;
        int zi = 0;
        for (std::int32_t k = row[i]; k < row[i + 1]; ++k) {
          const std::int32_t j = nbr[k];
          const Vec3 d = xi - X[j];
          const double rj = R[j], rs = ri + rj;
          const double d2 = norm2(d);
          bool in_range = false;  // apart, but within the range of a law that acts beyond contact
          if constexpr (K::beyond_contact) {
            if (d2 >= rs * rs) {
              const double rc = rs + (one_material ? c0 : model_.coeffs(M[i], M[j])).range_m;
              in_range = d2 < rc * rc;
            }
          }
          if (d2 >= rs * rs && !in_range) {
            // Out of range: forget the history of a contact that just ended
            if constexpr (H > 0) {
              double* h = hist + (std::size_t)k * H;
              bool any = false;
              for (int q2 = 0; q2 < H; ++q2) any |= h[q2] != 0.0;
              if (any)
                for (int q2 = 0; q2 < H; ++q2) h[q2] = 0.0;
            }
            continue;
          }
          const double imj = IM[j];
          if (imi + imj == 0.0) continue;  // two fixed granules: no dynamics between them
          const double dist = std::sqrt(d2);
          ContactInput in;
          in.n = d * (1.0 / dist);
          in.overlap = rs - dist;
          in.r_i = ri;
          in.r_j = rj;
          in.r_eff = ri * rj / rs;
          in.inv_m_eff = imi + imj;
          in.m_eff = 1.0 / in.inv_m_eff;
          if constexpr (K::needs_roll_inertia)
            in.i_roll = 1.0 / (imi / (1.4 * ri * ri) + imj / (1.4 * rj * rj));
          else
            in.i_roll = 0;
          in.vrel = (vi - V[j]) - cross(ri * wi + rj * W[j], in.n);
          in.wrel = wi - W[j];
          in.dt = dt;
          ContactOutput out;
          K::eval(one_material ? c0 : model_.coeffs(M[i], M[j]), in, hist + (std::size_t)k * H, out);
          fi += out.force;
          ti += out.torque_i;
          assert(j < next_end);  // the partner is in this slab or the next (neighbor.h)
          const bool own = j < own_end;
          Vec3& fj = own ? F[j] : FB[j - own_end];
          Vec3& tj = own ? T[j] : TB[j - own_end];
          std::int32_t& zj = own ? Z[j] : ZB[j - own_end];
          fj -= out.force;
          tj += out.torque_j;
          bool touching = !in_range;  // a contact (an open one carries no contact force)
          if constexpr (K::can_open) touching = touching && !out.open;
          if (touching) {
            ++zi;
            ++zj;
          }
        }
        F[i] += fi;
        T[i] += ti;
        Z[i] += zi;
        touching += zi;
      }
      if (done == s - 1 && s > 0) add_buffer(s, in);  // else: slab 0, or the previous slab is another thread's
      done = s;
      in = out;
    }
    // The terms this thread's last slab gave the next one, whose own rows are done (the barrier)
    if (done >= 0 && done + 1 < nslab) add_buffer(done + 1, in);
  }
  touching_ = touching;
}

template <class K>
void Engine::wall_forces_t() {
  constexpr int H = K::history;
  const std::int64_t n = (std::int64_t)p_.size();
  const int nw = (int)walls_.size();
  const std::int64_t nchunk = (n + kChunk - 1) / kChunk;
  wc_cur_.resize(nchunk);
  wc_prev_.resize(nchunk);
  const double dt = s_.dt, hdt = 0.5 * s_.dt;
  std::vector<int> wmat(nw);
  for (int w = 0; w < nw; ++w) wmat[w] = walls_[w]->material();
  // One memo per candidate, afresh after every list build (the candidates are new)
  if (wall_memo_stale_ || wall_memo_.size() != wall_cand_.size()) {
    wall_memo_.assign(wall_cand_.size(), WallMemo{});
    wall_memo_stale_ = false;
  }
  WallMemo* memo = wall_memo_.data();
  const bool skip = s_.skip_far_wall_samples;
  std::int64_t queries = 0, skipped = 0;
#pragma omp parallel for schedule(static) reduction(+ : queries, skipped) if (p_.size() >= kParallelMin)
  for (std::int64_t c = 0; c < nchunk; ++c) {
    WallContacts& cur = wc_cur_[c];
    const WallContacts& prev = wc_prev_[c];
    cur.clear();
    cur.force.assign(nw, Vec3{});
    cur.torque.assign(nw, Vec3{});
    cur.crossed.assign(nw, 0);
    cur.crossed_first.assign(nw, -1);
    std::size_t cursor = 0;
    const std::int64_t i1 = std::min(n, (c + 1) * kChunk);
    for (std::int64_t i = c * kChunk; i < i1; ++i) {
      // Granule-wall contacts through the same kernel (the wall: infinite radius and mass)
      for (std::int32_t k = wall_row_[i]; k < wall_row_[i + 1]; ++k) {
        const int w = wall_cand_[k];
        SurfacePoint sp;
        const PairCoeffs& cw = model_.coeffs(p_.material[i], wmat[w]);
        const double reach = K::beyond_contact ? cw.range_m : 0.0;  // act at gaps below this, m
        // A skipped sample (the wall's bound says no contact) gives what the query gives: nothing
        bool hit, was_skipped = false;
        if (skip) hit = walls_[w]->query_memo(p_.x[i], p_.radius[i], reach, sp, memo[k], was_skipped);
        else hit = walls_[w]->query(p_.x[i], p_.radius[i], reach, sp);
        ++queries;
        skipped += was_skipped;
        if (!hit || !(sp.gap < reach)) continue;
        double h[H > 0 ? H : 1] = {};
        while (cursor < prev.granule.size() &&
               (prev.granule[cursor] < i || (prev.granule[cursor] == i && prev.wall[cursor] < w)))
          ++cursor;
        if constexpr (H > 0)
          if (cursor < prev.granule.size() && prev.granule[cursor] == i && prev.wall[cursor] == w)
            for (int q = 0; q < H; ++q) h[q] = prev.hist[cursor * H + q];
        const double ri = p_.radius[i], imi = p_.inv_mass[i];
        if (!(imi > 0)) continue;  // a fixed granule does not feel walls
        if (sp.gap + ri < 0 && cur.crossed[w]++ == 0) cur.crossed_first[w] = (std::int32_t)i;  // centre inside
        ContactInput in;
        in.n = sp.normal;
        in.overlap = -sp.gap;
        in.r_i = ri;
        in.r_j = std::numeric_limits<double>::infinity();
        in.r_eff = ri;
        in.inv_m_eff = imi;
        in.m_eff = 1.0 / imi;
        in.i_roll = 1.4 * ri * ri / imi;
        in.vrel = p_.v[i] - cross(ri * p_.w[i], in.n) - sp.velocity;
        in.wrel = p_.w[i] - walls_[w]->state().angular_velocity;
        in.dt = dt;
        ContactOutput out;
        K::eval(cw, in, h, out);
        bool touching = sp.gap < 0;
        if constexpr (K::can_open) touching = touching && !out.open;
        if (touching) ++p_.wall_contacts[i];
        p_.f[i] += out.force;
        p_.t[i] += out.torque_i;
        cur.force[w] -= out.force;
        cur.torque[w] += cross(sp.point - walls_[w]->state().position, -out.force) + out.torque_j;
        if constexpr (H > 0) {
          if constexpr (K::beyond_contact) {  // apart: keep a record only for a history (a bridge)
            bool remember = sp.gap < 0;
            for (int q = 0; q < H; ++q) remember |= h[q] != 0.0;
            if (!remember) continue;
          }
          cur.granule.push_back((std::int32_t)i);
          cur.wall.push_back(w);
          cur.hist.insert(cur.hist.end(), h, h + H);
        }
      }
      // Second half kick
      p_.v[i] += (hdt * p_.inv_mass[i]) * p_.f[i];
      p_.w[i] += (hdt * p_.inv_inertia[i]) * p_.t[i];
    }
  }
  wc_cur_.swap(wc_prev_);
  wall_queries_ += queries;
  wall_skipped_ += skipped;
  // Wall totals, summed over chunks in order (thread-count independent)
  crossed_.assign(nw, 0);
  crossed_first_.assign(nw, -1);
  for (int w = 0; w < nw; ++w) {
    Vec3 fw, tw;
    for (std::int64_t c = 0; c < nchunk; ++c) {
      fw += wc_prev_[c].force[w];
      tw += wc_prev_[c].torque[w];
      if (wc_prev_[c].crossed[w] > 0 && crossed_[w] == 0) crossed_first_[w] = wc_prev_[c].crossed_first[w];
      crossed_[w] += wc_prev_[c].crossed[w];
    }
    walls_[w]->set_load(fw, tw);
  }
}

// ---- Diagnostics -------------------------------------------------------------------------------

double Engine::kinetic_energy() const {
  const std::int64_t n = (std::int64_t)p_.size();
  const std::int64_t nchunk = (n + kChunk - 1) / kChunk;
  std::vector<double> part(nchunk, 0.0);
#pragma omp parallel for schedule(static) if (p_.size() >= kParallelMin)
  for (std::int64_t c = 0; c < nchunk; ++c) {
    double s = 0;
    for (std::int64_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      if (!(p_.inv_mass[i] > 0)) continue;
      s += 0.5 * norm2(p_.v[i]) / p_.inv_mass[i] + 0.5 * norm2(p_.w[i]) / p_.inv_inertia[i];
    }
    part[c] = s;
  }
  double e = 0;
  for (double s : part) e += s;
  return e;
}

double Engine::mean_coordination() const {
  if (p_.size() == 0) return 0;
  std::int64_t z = 0;
  for (auto c : p_.coordination) z += c;
  return (double)z / (double)p_.size();
}

CoordinationStats Engine::coordination() const {
  CoordinationStats s;
  const std::size_t n = p_.size();
  if (n == 0) return s;
  std::int64_t z = 0, zm = 0, kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t zi = p_.coordination[i], all = zi + p_.wall_contacts[i];
    z += zi;
    if (all < 2) {
      ++s.rattlers;
    } else {
      zm += all;
      ++kept;
    }
  }
  s.raw_mean = (double)z / (double)n;
  s.mechanical = kept ? (double)zm / (double)kept : 0.0;
  return s;
}

double estimate_engine_memory_bytes(double granules, int hist_size, double pairs_per_granule) {
  // Per granule: the Particles arrays (as Particles::memory_bytes counts them), x_build_, wall_row_,
  // the list's row and its scratch copy, the rebuild's permutation (int32) and old->new map (int64)
  const double particle = 5 * sizeof(Vec3) + 3 * sizeof(double) + 4 * sizeof(std::int32_t) + sizeof(std::int64_t);
  const double engine = 3 * sizeof(float) + sizeof(std::int32_t) + 2 * sizeof(std::int32_t) + sizeof(std::int32_t) +
                        sizeof(std::int64_t);
  // Vectors grown by push_back hold between one and two times their size (capacity doubling): 1.5
  const double per_granule = 1.5 * (particle + engine);
  const double per_pair = 2.0 * (sizeof(std::int32_t) + hist_size * sizeof(double));
  return granules * (per_granule + pairs_per_granule * per_pair);
}

std::size_t Engine::memory_bytes() const {
  std::size_t b = p_.memory_bytes() + nl_.memory_bytes() + x_build_.capacity() * sizeof(F3) +
                  (wall_row_.capacity() + wall_cand_.capacity()) * sizeof(std::int32_t) +
                  wall_memo_.capacity() * sizeof(WallMemo);
  for (const SlabBuffers& sb : slab_bufs_)
    for (int q = 0; q < 2; ++q)
      b += (sb.f[q].capacity() + sb.t[q].capacity()) * sizeof(Vec3) + sb.z[q].capacity() * sizeof(std::int32_t);
  for (const auto* v : {&wc_cur_, &wc_prev_})
    for (const auto& c : *v)
      b += (c.granule.capacity() + c.wall.capacity()) * sizeof(std::int32_t) + c.hist.capacity() * sizeof(double) +
           (c.force.capacity() + c.torque.capacity()) * sizeof(Vec3);
  return b;
}

}  // namespace tiledem
