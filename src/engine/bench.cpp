#include "bench.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "binary_io.h"
#include "engine.h"
#include "insertion.h"
#include "lammps_data.h"

namespace tiledem {

namespace {

// The reference bed (LAMMPS gran/hooke/history setup): spheres of 1 mm +- 5 %, 2000 kg/m^3,
// k_n = 13548 N/m, k_t = 2/7 k_n, e = 0.5, mu = 0.5, dt = 1 us, in a 40 x 40 mm box with frictional
// walls, Verlet skin 0.1 mm. Larger beds keep the height and widen the box.
constexpr double kDiameter = 1e-3, kDensity = 2000, kKn = 13548, kDt = 1e-6, kSkin = 0.1e-3;
constexpr double kRefGranules = 50544, kRefSide = 40e-3;

// The bed's physics in the box [lo, hi]: walls on the four sides and the floor, open top; granules
// that leave [lo - 1 cm, hi] (x, y, and below the floor) or rise above domain_top are removed.
Engine make_box_engine(const Vec3& lo, const Vec3& hi, double domain_top, double density, bool rolling) {
  ContactLawConfig law;
  law.rolling = rolling ? RollingLaw::epsd : RollingLaw::none;
  PairCoeffs c;
  c.kn = kKn;
  c.kt_over_kn = 2.0 / 7.0;
  c.set_restitution(0.5);
  c.mu = 0.5;
  c.mu_r = rolling ? 0.1 : 0.0;
  c.zeta_r = rolling ? 0.3 : 0.0;
  ContactModel m = ContactModel::single(law, c, density);
  int wall = m.add_material("wall", 0);
  m.set_pair(0, wall, c);
  EngineSettings s;
  s.skin = kSkin;
  s.domain_lo = lo - Vec3{0.01, 0.01, 0.01};
  s.domain_hi = {hi.x + 0.01, hi.y + 0.01, domain_top};
  Engine eng(std::move(m), s);
  add_box_walls(eng.walls(), lo, hi, wall, "box_", true);
  eng.invalidate();
  return eng;
}

Engine make_bench_engine(std::int64_t n, bool rolling, double& side) {
  side = kRefSide * std::sqrt(n / kRefGranules);
  return make_box_engine({0, 0, 0}, {side, side, 1.0}, 0.5, kDensity, rolling);
}

std::string cache_path(const BenchOptions& o) {
  std::string dir = o.cache_dir;
  if (dir.empty()) {
    const char* x = std::getenv("XDG_CACHE_HOME");
    const char* h = std::getenv("HOME");
    dir = x ? std::string(x) + "/tiledem" : std::string(h ? h : ".") + "/.cache/tiledem";
  }
  std::filesystem::create_directories(dir);
  return dir + "/bench-bed-" + std::to_string(o.granules) + (o.rolling ? "-rolling" : "") + "-v3.state";
}

// Pour and settle with the real stiffness: random insertion at solid fraction 0.25 with a downward
// velocity of 1 m/s (the fall takes ~30 ms instead of ~90 ms; impacts stay below 1.5 m/s, overlaps
// below 2 % of the radius), then a rest under a background drag, then free.
void settle(Engine& eng, std::int64_t n, double side, bool verbose) {
  SieveCurve sc;
  sc.size_m = {0.95 * kDiameter, 1.05 * kDiameter};
  sc.passing = {0.0, 1.0};
  SieveSampler sizes(sc, "bench");
  double vol = n * M_PI / 6 * kDiameter * kDiameter * kDiameter;
  InsertRequest req;
  req.lo = {0, 0, 0};
  req.hi = {side, side, vol / 0.25 / (side * side)};
  req.count = n;
  req.max_packing = 0.3;
  req.attempts_per_granule = 1000;
  req.velocity = {0, 0, -1.0};
  std::mt19937_64 rng(2026);
  InsertResult r = insert_random(eng, sizes, req, rng);
  if (verbose) std::fprintf(stderr, "bench: inserted %lld granules, settling (once; the bed is cached)\n", (long long)r.inserted);
  auto phase = [&](const char* name, double gamma, double dt, int blocks) {
    eng.set_background_damping(gamma);
    eng.set_time_step(dt);
    for (int k = 0; k < blocks; ++k) {
      eng.run(2500);
      if (verbose)
        std::fprintf(stderr, "  %s: t = %.3f s, contacts/granule %.2f, KE %.3g J\n", name, eng.time(),
                     eng.mean_coordination(), eng.kinetic_energy());
    }
  };
  phase("fall", 0, 2 * kDt, 6);
  phase("rest (drag 50/s)", 50, kDt, 8);
  phase("free", 0, kDt, 4);
}

// Relax a bed made of copies of the base bed (fresh contacts at the seams and everywhere).
void relax(Engine& eng, bool verbose) {
  eng.set_time_step(kDt);
  eng.set_background_damping(50);
  for (int k = 0; k < 4; ++k) {
    eng.run(1000);
    if (verbose) std::fprintf(stderr, "  relax copies (drag 50/s): t = %.4f s, contacts/granule %.2f\n", eng.time(), eng.mean_coordination());
  }
  eng.set_background_damping(0);
  eng.run(2000);
}

// The pour's start: n granules of the bed's sizes at random (solid fraction 0.15) in a column standing
// on the floor of the 40 x 40 mm box, all moving down at 1 m/s.
constexpr double kPourFraction = 0.15, kPourSpeed = 1.0;
Engine make_pour(std::int64_t n, bool verbose) {
  const double side = kRefSide;
  const double vol = n * M_PI / 6 * kDiameter * kDiameter * kDiameter;
  const double top = vol / kPourFraction / (side * side);
  Engine eng = make_box_engine({0, 0, 0}, {side, side, 1.0}, top + 0.02, kDensity, false);
  SieveCurve sc;
  sc.size_m = {0.95 * kDiameter, 1.05 * kDiameter};
  sc.passing = {0.0, 1.0};
  SieveSampler sizes(sc, "bench");
  InsertRequest req;
  req.lo = {0, 0, 0};
  req.hi = {side, side, top};
  req.count = n;
  req.max_packing = 0.2;
  req.attempts_per_granule = 1000;
  req.velocity = {0, 0, -kPourSpeed};
  std::mt19937_64 rng(2027);
  InsertResult r = insert_random(eng, sizes, req, rng);
  if (r.inserted != n)
    throw std::runtime_error("bench --pour: only " + std::to_string(r.inserted) + " of " + std::to_string(n) +
                             " granules found a place in the column");
  if (verbose)
    std::fprintf(stderr, "bench: pour of %lld granules, a column 40 x 40 x %.1f mm at solid fraction %.2f falling at %.1f m/s\n",
                 (long long)n, top * 1e3, kPourFraction, kPourSpeed);
  return eng;
}

// Granules of a LAMMPS data file in the box of its header (one material: the file's density, which
// must be the same for all; atom types are not told apart).
Engine engine_from_data(const std::string& path, bool rolling, bool verbose) {
  LammpsData d = read_lammps_data(path);
  if (d.atoms.empty()) throw DataFileError(path + ": no atoms");
  const double rho = d.atoms[0].density;
  for (const DataAtom& a : d.atoms)
    if (std::fabs(a.density - rho) > 1e-9 * rho)
      throw DataFileError(path + ": atom " + std::to_string(a.id) + " has density " + std::to_string(a.density) +
                          " kg/m^3, atom " + std::to_string(d.atoms[0].id) + " " + std::to_string(rho) +
                          ": the bench takes one density");
  Engine eng = make_box_engine(d.lo, {d.hi.x, d.hi.y, d.lo.z + 1.0}, d.hi.z, rho, rolling);
  for (const DataAtom& a : d.atoms) {
    std::size_t i = eng.add_granule(a.x, 0.5 * a.diameter, 0);
    eng.particles().v[i] = a.v;
    eng.particles().w[i] = a.w;
  }
  if (verbose)
    std::fprintf(stderr, "bench: %zu granules from %s (box %.4g x %.4g x %.4g m)\n", d.atoms.size(), path.c_str(),
                 d.hi.x - d.lo.x, d.hi.y - d.lo.y, d.hi.z - d.lo.z);
  return eng;
}

// The engine's granules as a LAMMPS data file: the box is the walls' (x, y, floor) up to 1 cm above
// the highest granule; ids 1..N in the engine's order.
void write_data_file(const Engine& eng, const std::string& path, const std::string& what) {
  LammpsData d;
  const Particles& p = eng.particles();
  d.lo = {eng.settings().domain_lo.x + 0.01, eng.settings().domain_lo.y + 0.01, eng.settings().domain_lo.z + 0.01};
  // The top: 1 cm above the highest granule (within the domain): a box no taller than the granules
  // need, so that LAMMPS's bins (which fill the box) cost what the granules need
  double ztop = d.lo.z;
  for (const Vec3& x : p.x) ztop = std::max(ztop, x.z);
  d.hi = {eng.settings().domain_hi.x - 0.01, eng.settings().domain_hi.y - 0.01,
          std::min(eng.settings().domain_hi.z, ztop + 0.01)};
  d.has_velocities = true;
  for (std::size_t i = 0; i < p.size(); ++i) {
    DataAtom a;
    a.id = (std::int64_t)i + 1;
    a.diameter = 2 * p.radius[i];
    a.density = eng.model().density(p.material[i]);
    a.x = p.x[i];
    a.v = p.v[i];
    a.w = p.w[i];
    d.atoms.push_back(a);
  }
  write_lammps_data(path, d, "tiledem bench: " + what + " (atom_style sphere, units si)");
}

// Save a bed atomically.
void save_bed(const Engine& eng, const std::string& path) {
  std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    eng.save(out);
  }
  std::filesystem::rename(tmp, path);
}

bool load_bed(Engine& eng, const std::string& path, bool verbose) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  try {
    eng.load(in);
    return true;
  } catch (const std::exception& e) {
    if (verbose) std::fprintf(stderr, "bench: cached bed %s unusable (%s), rebuilding\n", path.c_str(), e.what());
    return false;
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// The settled bed (built once and cached).
Engine settled_bed(const BenchOptions& opt, double& side) {
  // Beds up to the reference size are poured as they are; larger ones (and the rolling variant) are
  // k x k copies of the poured reference bed, relaxed together: a 200 000-granule bed costs the same
  // pour as the reference one.
  const std::int64_t ref = (std::int64_t)kRefGranules;
  const int tiles = opt.granules > ref ? (int)std::lround(std::sqrt((double)opt.granules / ref)) : 1;
  const std::int64_t n_base = tiles > 1 || opt.rolling ? ref : opt.granules;
  BenchOptions base_opt = opt;
  base_opt.granules = n_base;
  base_opt.rolling = false;
  Engine base = make_bench_engine(n_base, false, side);
  if (!load_bed(base, cache_path(base_opt), opt.verbose)) {
    base = make_bench_engine(n_base, false, side);
    settle(base, n_base, side, opt.verbose);
    save_bed(base, cache_path(base_opt));
  }
  Engine eng = make_bench_engine((std::int64_t)tiles * tiles * n_base, opt.rolling, side);
  if (tiles == 1 && !opt.rolling) {
    eng = std::move(base);
  } else if (!load_bed(eng, cache_path(opt), opt.verbose)) {
    eng = make_bench_engine((std::int64_t)tiles * tiles * n_base, opt.rolling, side);
    const double base_side = side / tiles;
    const Particles& bp = base.particles();
    for (int tx = 0; tx < tiles; ++tx)
      for (int ty = 0; ty < tiles; ++ty)
        for (std::size_t i = 0; i < bp.size(); ++i)
          eng.add_granule(bp.x[i] + Vec3{tx * base_side, ty * base_side, 0}, bp.radius[i], 0);
    if (opt.verbose)
      std::fprintf(stderr, "bench: %d x %d copies of the reference bed (%zu granules)%s\n", tiles, tiles,
                   eng.particles().size(), opt.rolling ? ", rolling resistance on" : "");
    relax(eng, opt.verbose);
    save_bed(eng, cache_path(opt));
  }
  return eng;
}

}  // namespace

BenchReport run_bench(const BenchOptions& opt) {
  BenchReport rep;
  if (opt.pour && !opt.data_file.empty()) throw ConfigError("bench: --pour and --data exclude each other");
  if (opt.pour && opt.rolling) throw ConfigError("bench: --pour is timed without rolling resistance");
  double side = 0;
  const double t0 = omp_get_wtime();
  const bool settled = !opt.pour && opt.data_file.empty();
  Engine eng = opt.pour ? make_pour(opt.granules, opt.verbose)
               : settled ? settled_bed(opt, side)
                         : engine_from_data(opt.data_file, opt.rolling, opt.verbose);
  rep.source = opt.pour ? "pour" : settled ? "settled bed" : opt.data_file;
  if (!opt.write_data.empty()) {
    write_data_file(eng, opt.write_data, rep.source);
    if (opt.verbose) std::fprintf(stderr, "bench: wrote %s\n", opt.write_data.c_str());
  }
  rep.settle_seconds = omp_get_wtime() - t0;
  eng.set_time_step(kDt);
  const std::string state = [&] {
    std::ostringstream o;
    eng.save(o);
    return o.str();
  }();
  rep.granules = (std::int64_t)eng.particles().size();
  rep.kinetic_energy_start = eng.kinetic_energy();

  // Bed description: contacts per granule and solid fraction of the interior
  eng.run(1);
  rep.contacts_per_granule = eng.mean_coordination();
  if (settled) {
    const auto& p = eng.particles();
    double ztop = 0;
    for (const auto& x : p.x) ztop = std::max(ztop, x.z);
    double zc = 0.8 * ztop, margin = 3 * kDiameter, solid = 0;
    // Solid volume in the box [margin, side - margin]^2 x [margin, zc]; spheres cut by the
    // boundary are counted by the fraction of their centre inside (adequate at 1 mm resolution).
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3& x = p.x[i];
      if (x.x > margin && x.x < side - margin && x.y > margin && x.y < side - margin && x.z > margin && x.z < zc)
        solid += 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3);
    }
    rep.packing_fraction = solid / ((side - 2 * margin) * (side - 2 * margin) * (zc - margin));
  }
  rep.bytes_per_granule = (double)eng.memory_bytes() / rep.granules;

  // LAMMPS measures per core on one rank; here a granule is a particle-step of every step it exists
  // (the pour loses none: the box is closed but for the top, far above the column)
  int max_threads = omp_get_max_threads();
  // Repetitions round-robin over the thread counts (1, 2, 1, 2, ...): on a shared machine a burst of
  // load then hits every thread count alike, and the speed-up is a ratio of like with like.
  rep.results.resize(opt.threads.size());
  for (std::size_t k = 0; k < opt.threads.size(); ++k) rep.results[k].threads = opt.threads[k];
  std::vector<std::vector<double>> shares(rep.results.size()), cpu_rates(rep.results.size());
  for (int r = 0; r < opt.repeats; ++r)
    for (BenchResult& br : rep.results) {
      omp_set_num_threads(br.threads);
      std::istringstream in(state);
      eng.load(in);
      eng.run(100);  // warm-up
      const EngineTimers tm0 = eng.timers();
      const int builds0 = eng.neighbours().builds;
      double t0 = omp_get_wtime();
      const std::clock_t c0 = std::clock();
      eng.run(opt.steps);
      double el = omp_get_wtime() - t0;
      const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
      cpu_rates[&br - rep.results.data()].push_back(cpu > 0 ? (double)eng.particles().size() * opt.steps / cpu : 0.0);
      const EngineTimers& tm = eng.timers();
      const double loop = (tm.integrate - tm0.integrate) + (tm.neighbour - tm0.neighbour) + (tm.pair - tm0.pair) +
                          (tm.wall - tm0.wall);
      shares[&br - rep.results.data()].push_back(loop > 0 ? (tm.neighbour - tm0.neighbour) / loop : 0.0);
      br.builds_per_1000_steps = 1000.0 * (eng.neighbours().builds - builds0) / (double)opt.steps;
      br.samples.push_back((double)eng.particles().size() * opt.steps / el);
      if (r == 0 && &br == &rep.results.front()) {
        rep.contacts_per_granule_end = eng.mean_coordination();
        rep.kinetic_energy_end = eng.kinetic_energy();
        rep.granules_end = (std::int64_t)eng.particles().size();
      }
      std::ostringstream o;
      eng.save(o);
      const std::uint64_t fp = binary::fnv1a64(o.str());
      if (br.samples.size() == 1 && &br == &rep.results.front()) rep.fingerprint = fp;
      if (fp != rep.fingerprint) rep.deterministic = false;
    }
  for (BenchResult& br : rep.results) {
    br.particle_steps_per_s = median(br.samples);
    br.neighbour_share = median(shares[&br - rep.results.data()]);
    br.cpu_particle_steps_per_s = median(cpu_rates[&br - rep.results.data()]);
    if (opt.verbose)
      std::fprintf(stderr, "bench: %d thread(s): %.3g particle-steps/s (median of %d, range %.3g-%.3g), neighbour list %.1f %% of the loop, %.1f builds per 1000 steps\n", br.threads,
                   br.particle_steps_per_s, opt.repeats, *std::min_element(br.samples.begin(), br.samples.end()),
                   *std::max_element(br.samples.begin(), br.samples.end()), 100 * br.neighbour_share, br.builds_per_1000_steps);
  }
  omp_set_num_threads(max_threads);
  return rep;
}

}  // namespace tiledem
