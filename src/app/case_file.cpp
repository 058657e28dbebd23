#include "case_file.h"


#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "case_reader.h"
#include "input_file.h"
#include "csv_fields.h"
#include "format.h"
#include "observer.h"
#include "stage.h"
#include "overrides.h"
#include "scale.h"

namespace tiledem {

namespace {

namespace fs = std::filesystem;
using namespace casefile;

constexpr double kPi = 3.14159265358979323846;


// Where each YAML document of a stream starts. yaml-cpp 0.7 (Debian 12) loops for ever, allocating,
// in YAML::LoadAll on some malformed streams, e.g. a lone "," (jbeder/yaml-cpp#1040; fixed upstream
// in 0.8.0 by #1319): its parser then reports document after document at the same token. Here the
// documents are walked with an event handler that records only where each one starts, and the walk
// stops when a document starts where the previous one did; `stuck` is set then (a syntax error at
// that mark). Found by the case-file fuzzer (tests/fuzz/fuzz_case.cpp).
struct DocumentStarts : YAML::EventHandler {
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& m) override { starts.push_back(m); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

std::vector<YAML::Mark> document_starts(const std::string& yaml, bool& stuck) {
  std::istringstream in(yaml);
  YAML::Parser parser(in);
  DocumentStarts h;
  stuck = false;
  while (parser.HandleNextDocument(h)) {
    const std::size_t n = h.starts.size();
    if (n >= 2 && h.starts[n - 1].pos == h.starts[n - 2].pos) {
      h.starts.pop_back();
      stuck = true;
      break;
    }
  }
  return h.starts;
}


// splitmix64: decorrelated per-source seeds from the case seed.
std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// ---- Sections ------------------------------------------------------------------------------------

void read_materials(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  std::vector<MapReader> items = root.maps("materials");
  check_unique(ctx, items, "material");
  for (const MapReader& m : items) {
    MaterialConfig mat;
    mat.name = m.str("name");
    mat.density_kg_m3 = m.number("density_kg_m3");
    mat.youngs_modulus_pa = m.number("youngs_modulus_Pa");
    mat.poisson_ratio = m.number("poisson_ratio");
    cfg.materials.push_back(mat);
  }
}

std::vector<std::string> material_names(const CaseConfig& cfg) {
  std::vector<std::string> names;
  for (const MaterialConfig& m : cfg.materials) names.push_back(m.name);
  return names;
}

void read_contact(const MapReader& root, CaseConfig& cfg) {
  MapReader c = root.map("contact");
  // The schema has checked each value against the engine's slot names
  for (ContactSlot s : {ContactSlot::normal, ContactSlot::tangential, ContactSlot::rolling, ContactSlot::cohesion})
    if (!set_slot_by_name(cfg.law, s, c.str(slot_name(s))))
      throw std::logic_error(std::string("contact.") + slot_name(s) + ": a value the schema let through");
}

// Mindlin's no-slip tangential stiffness over the Hertz tangent normal stiffness, k_t / S_n = 8 G* a /
// (2 E* a) = 4 G* / E*, with 1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b, G = E / (2 (1 + nu)), and 1/E* =
// (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b (Mindlin 1949; Di Renzo & Di Maio 2004, eq. 13): 2(1 - nu)/(2 - nu)
// for like materials. A material without a modulus is rigid (no term); `fallback` when both are.
double mindlin_kt_over_kn(const CaseConfig& cfg, const std::string& a, const std::string& b, double fallback) {
  double inv_g = 0, inv_e = 0;
  for (const std::string& name : {a, b})
    for (const MaterialConfig& m : cfg.materials)
      if (m.name == name && m.youngs_modulus_pa > 0) {
        const double nu = m.poisson_ratio, e = m.youngs_modulus_pa, g = e / (2 * (1 + nu));
        inv_g += (2 - nu) / g;
        inv_e += (1 - nu * nu) / e;
        break;
      }
  return inv_g > 0 ? 4.0 * inv_e / inv_g : fallback;
}

void read_pairs(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  const std::vector<std::string> known = material_names(cfg);
  std::vector<std::pair<std::set<std::string>, Where>> seen;
  for (const MapReader& m : root.maps("pairs")) {
    PairConfig p;
    auto names = m.strings("materials");
    p.a = names.at(0).first;
    p.b = names.at(1).first;
    for (std::size_t i = 0; i < 2; ++i)
      check_name(ctx, names[i].first, known, "material", names[i].second, item_path(m.path("materials"), i));

    // The same pair twice (in either order)
    std::set<std::string> key = {p.a, p.b};
    for (const auto& [s, w] : seen)
      if (s == key)
        ctx.add(m.at("materials"), m.path("materials"),
                "pair `" + p.a + "`-`" + p.b + "` is given twice (first at line " + std::to_string(w.line) + ")");
    seen.push_back({key, m.at("materials")});

    p.kn_n_m = m.number("kn_N_m");
    p.k2_over_k1 = m.opt_number("k2_over_k1").value_or(1.0);
    p.kt_over_kn = m.has("kt_over_kn") || cfg.law.normal != NormalLaw::hertz ? m.number("kt_over_kn")
                                                                             : mindlin_kt_over_kn(cfg, p.a, p.b, m.number("kt_over_kn"));
    p.limit_damping = m.boolean("limit_damping");
    p.restitution = m.opt_number("restitution");
    p.damping_ns_m = m.opt_number("damping_Ns_m");
    p.friction = m.has("friction_angle_deg") ? std::tan(m.number("friction_angle_deg") * kPi / 180.0)
                                              : m.number("friction");
    p.rolling_friction = m.number("rolling_friction");
    p.rolling_damping_ratio = m.number("rolling_damping_ratio");
    p.cohesion_energy_j_m3 = m.number("cohesion_energy_J_m3");
    p.liquid_volume_m3 = m.number("liquid_volume_m3");
    p.surface_tension_n_m = m.number("surface_tension_N_m");
    p.contact_angle_rad = m.has("contact_angle_deg") ? m.number("contact_angle_deg") * kPi / 180.0
                                                     : (m.has("contact_angle_rad") ? m.number("contact_angle_rad") : 0.0);

    // Parameters of a slot that the contact law does not use are refused, not silently ignored
    if (cfg.law.normal == NormalLaw::hysteretic && !m.has("k2_over_k1"))
      ctx.add(m.at("materials"), m.path("k2_over_k1"),
              "`contact.normal: hysteretic` needs `k2_over_k1` (>= 1: the unloading stiffness k2 over the loading stiffness k1 = `kn_N_m`) on every pair");
    if (cfg.law.normal != NormalLaw::hysteretic && m.has("k2_over_k1"))
      ctx.add(m.at("k2_over_k1"), m.path("k2_over_k1"),
              "`k2_over_k1` is a parameter of the hysteretic normal law: needs `contact.normal: hysteretic` (it is `" +
                  slot_choice(cfg.law, ContactSlot::normal) + "`)");
    if (cfg.law.rolling == RollingLaw::none && p.rolling_friction > 0)
      ctx.add(m.at("rolling_friction"), m.path("rolling_friction"), "rolling friction needs `contact.rolling: epsd` or `cdt` (it is `none`)");
    if (cfg.law.rolling != RollingLaw::epsd && p.rolling_damping_ratio > 0)
      ctx.add(m.at("rolling_damping_ratio"), m.path("rolling_damping_ratio"), "rolling damping is a part of the EPSD law: needs `contact.rolling: epsd`");
    if (cfg.law.cohesion != CohesionLaw::sjkr && p.cohesion_energy_j_m3 > 0)
      ctx.add(m.at("cohesion_energy_J_m3"), m.path("cohesion_energy_J_m3"), "cohesion energy needs `contact.cohesion: sjkr` (it is `" + slot_choice(cfg.law, ContactSlot::cohesion) + "`)");
    if (cfg.law.cohesion == CohesionLaw::capillary) {
      for (const char* k : {"liquid_volume_m3", "surface_tension_N_m"})
        if (!(m.number(k) > 0))
          ctx.add(m.has(k) ? m.at(k) : m.at("materials"), m.path(k), std::string("`contact.cohesion: capillary` needs `") + k + "` > 0 on every pair");
    } else {
      for (const char* k : {"liquid_volume_m3", "surface_tension_N_m", "contact_angle_deg", "contact_angle_rad"})
        if (m.has(k) && m.number(k) > 0)
          ctx.add(m.at(k), m.path(k), std::string("`") + k + "` is a parameter of the liquid bridge: needs `contact.cohesion: capillary`");
    }
    cfg.pairs.push_back(p);
  }
}

void read_sieve(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  MapReader s = root.map("sieve");
  std::vector<double> sizes = s.numbers("sizes_m"), passing = s.numbers("passing_percent");
  if (sizes.size() != passing.size()) {
    ctx.add(s.at("passing_percent"), s.path("passing_percent"),
            "has " + std::to_string(passing.size()) + " values but `sizes_m` has " + std::to_string(sizes.size()));
    return;
  }
  for (std::size_t i = 1; i < sizes.size(); ++i)
    if (!(sizes[i] > sizes[i - 1])) {
      ctx.add(s.at("sizes_m", i), item_path(s.path("sizes_m"), i), "sieve sizes must increase strictly (" +
              num(sizes[i - 1]) + " then " + num(sizes[i]) + ")");
      break;
    }
  for (std::size_t i = 1; i < passing.size(); ++i)
    if (passing[i] < passing[i - 1]) {
      ctx.add(s.at("passing_percent", i), item_path(s.path("passing_percent"), i),
              "cumulative passing must not decrease (" + num(passing[i - 1]) + " then " +
                  num(passing[i]) + ")");
      break;
    }
  if (!passing.empty() && std::abs(passing.back() - 100.0) > 1e-9)
    ctx.add(s.at("passing_percent", passing.size() - 1), item_path(s.path("passing_percent"), passing.size() - 1),
            "the sieve curve must end at 100 % passing (got " + num(passing.back()) + ")");
  cfg.sieve.size_m = sizes;
  for (double p : passing) cfg.sieve.passing.push_back(p / 100.0);
}

void read_domain(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  MapReader d = root.map("domain");
  cfg.domain_lo = d.vec3("lo_m");
  cfg.domain_hi = d.vec3("hi_m");
  check_box(ctx, d, cfg.domain_lo, cfg.domain_hi, "lo_m", "hi_m");
}

// ---- Granule lists -------------------------------------------------------------------------------

// Where a listed granule is written: its map in the case file, or its row of the CSV file.
struct GranuleAt {
  std::string file;
  Where at;
  std::string path;  // key path (the entry, or the source's `file`)
};

void add_at(Context& ctx, const GranuleAt& g, const std::string& message) {
  ctx.problems.push_back({g.file, g.at.line, g.at.column, g.path, message});
}

// The columns a granule CSV may have (units in the names, as the case file's keys).
const std::vector<std::string>& granule_columns() {
  static const std::vector<std::string> c{"x_m",      "y_m",      "z_m",      "radius_m", "diameter_m", "vx_m_s",
                                          "vy_m_s",   "vz_m_s",   "wx_rad_s", "wy_rad_s", "wz_rad_s",   "material"};
  return c;
}

// The granules of a CSV file (granule_columns(), any order, a header first); every bad line is a
// problem at file:line (at most kMaxFileProblems).
void read_granule_csv(Context& ctx, const MapReader& m, SourceConfig& s, std::vector<GranuleAt>& at) {
  constexpr std::size_t kMaxFileProblems = 20;
  const std::string& path = s.granules_file;
  std::istringstream in;
  try {  // a regular file of bounded size (a FIFO or a device would hang or fill the memory)
    in.str(read_input_file(path, m.path("file"), kMaxTableFileBytes));
  } catch (const InputFileError& e) {
    ctx.add(m.at("file"), m.path("file"), std::string("cannot read the granule file: ") + e.what());
    return;
  }
  const std::size_t problems0 = ctx.problems.size();
  auto bad = [&](int line, const std::string& msg) {
    if (ctx.problems.size() - problems0 < kMaxFileProblems) ctx.problems.push_back({path, line, 0, m.path("file"), msg});
  };
  std::vector<int> col(granule_columns().size(), -1);  // column index of each known name
  std::size_t width = 0;                                 // 0 until the header is read
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    const std::string t = csv_trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = csv_fields(t);
    if (width == 0) {
      width = f.size();
      for (std::size_t k = 0; k < f.size(); ++k) {
        const auto& names = granule_columns();
        const auto it = std::find(names.begin(), names.end(), f[k]);
        if (it == names.end()) {
          const std::string near = nearest_word(f[k], names);
          bad(no, "unknown column `" + f[k] + "`" + (near.empty() ? "" : ", did you mean `" + near + "`?") +
                      " (columns: x_m, y_m, z_m, radius_m or diameter_m, vx_m_s, vy_m_s, vz_m_s, wx_rad_s, wy_rad_s, "
                      "wz_rad_s, material)");
          continue;
        }
        int& c = col[static_cast<std::size_t>(it - names.begin())];
        if (c >= 0) bad(no, "column `" + f[k] + "` is given twice");
        c = static_cast<int>(k);
      }
      for (int k = 0; k < 3; ++k)
        if (col[k] < 0) bad(no, "the header needs a column `" + granule_columns()[k] + "`");
      if ((col[3] >= 0) == (col[4] >= 0)) bad(no, "the header needs one of the columns `radius_m` and `diameter_m`");
      if (ctx.problems.size() > problems0) return;
      continue;
    }
    if (f.size() != width) {
      bad(no, "has " + std::to_string(f.size()) + " values for " + std::to_string(width) + " columns");
      continue;
    }
    GranuleSpec g;
    g.material = s.material;
    double v[11] = {};
    bool ok = true;
    for (std::size_t k = 0; k < 11; ++k) {
      if (col[k] < 0) continue;
      const std::string& x = f[static_cast<std::size_t>(col[k])];
      if (!parse_number(x, v[k]) || !std::isfinite(v[k])) {
        bad(no, "`" + granule_columns()[k] + "`: `" + x + "` is not a finite number");
        ok = false;
      }
    }
    if (col[11] >= 0) g.material = f[static_cast<std::size_t>(col[11])];
    if (!ok) continue;
    g.position_m = {v[0], v[1], v[2]};
    g.radius_m = col[3] >= 0 ? v[3] : 0.5 * v[4];
    g.velocity_m_s = {v[5], v[6], v[7]};
    g.angular_velocity_rad_s = {v[8], v[9], v[10]};
    if (!(g.radius_m > 0)) {
      bad(no, "the radius must be > 0 m (got " + num(g.radius_m) + ")");
      continue;
    }
    g.where = path + ":" + std::to_string(no);
    s.granules.push_back(g);
    at.push_back({path, {no, 0}, m.path("file")});
  }
  if (width == 0) ctx.add(m.at("file"), m.path("file"), "the granule file " + path + " has no header (`x_m,y_m,z_m,radius_m,...`)");
  else if (s.granules.empty() && ctx.problems.size() == problems0)
    ctx.add(m.at("file"), m.path("file"), "the granule file " + path + " lists no granule");
}

// A `kind: list` source: its granules (inline or from the file), each in the domain, none overlapping
// another (a sweep along x: granules closer than their radii).
void read_granule_list(Context& ctx, const MapReader& m, const CaseConfig& cfg, SourceConfig& s) {
  s.list = true;
  const std::vector<std::string> known = material_names(cfg);
  if (cfg.coarse_grain != 1)
    ctx.add(m.at("kind"), m.path("kind"), "a granule list is not coarse-grained (its sizes and places are the "
            "simulated ones): it needs `scale.coarse_grain: 1` (it is " + num(cfg.coarse_grain) + ")");
  std::vector<GranuleAt> at;
  if (m.has("granules")) {
    for (const MapReader& g : m.maps("granules")) {
      GranuleSpec x;
      x.position_m = g.vec3("position_m");
      x.radius_m = g.has("radius_m") ? g.number("radius_m") : 0.5 * g.number("diameter_m");
      x.velocity_m_s = g.vec3("velocity_m_s");
      x.angular_velocity_rad_s = g.vec3("angular_velocity_rad_s");
      x.material = g.has("material") ? g.str("material") : s.material;
      if (g.has("material")) check_name(ctx, x.material, known, "material", g.at("material"), g.path("material"));
      x.where = ctx.file + ":" + std::to_string(g.at().line);
      s.granules.push_back(x);
      at.push_back({ctx.file, g.at(), g.path()});
    }
  } else {
    s.granules_file = resolve_path(ctx, m.str("file"));
    read_granule_csv(ctx, m, s, at);
    for (std::size_t i = 0; i < s.granules.size(); ++i)
      if (s.granules[i].material != s.material)
        check_name(ctx, s.granules[i].material, known, "material", at[i].at, at[i].path);
  }
  // In the domain
  const std::vector<GranuleSpec>& g = s.granules;
  for (std::size_t i = 0; i < g.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (g[i].position_m[k] - g[i].radius_m < cfg.domain_lo[k] || g[i].position_m[k] + g[i].radius_m > cfg.domain_hi[k]) {
        add_at(ctx, at[i], "the granule is not inside the domain (`domain.lo_m`, `domain.hi_m`): it would be removed at once");
        break;
      }
  // Not overlapping each other: sorted by x, only granules closer in x than the two largest radii
  std::vector<std::size_t> order(g.size());
  double r_max = 0;
  for (std::size_t i = 0; i < g.size(); ++i) order[i] = i, r_max = std::max(r_max, g[i].radius_m);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return g[a].position_m.x < g[b].position_m.x || (g[a].position_m.x == g[b].position_m.x && a < b);
  });
  std::size_t reported = 0;
  for (std::size_t p = 0; p < order.size() && reported < 10; ++p)
    for (std::size_t q = p + 1; q < order.size() && reported < 10; ++q) {
      const GranuleSpec &a = g[order[p]], &b = g[order[q]];
      if (b.position_m.x - a.position_m.x >= 2 * r_max) break;
      const double d = norm(b.position_m - a.position_m), sum = a.radius_m + b.radius_m;
      if (!(d < sum)) continue;
      const std::size_t first = std::min(order[p], order[q]), second = std::max(order[p], order[q]);
      add_at(ctx, at[second], "overlaps the granule at " + g[first].where + " by " + num(sum - d) + " m (centres " +
                                  num(d) + " m apart, radii " + num(g[first].radius_m) + " + " + num(g[second].radius_m) + " m)");
      ++reported;
    }
}

void read_sources(Context& ctx, const MapReader& root, CaseConfig& cfg, std::vector<std::string>& names) {
  const std::vector<std::string> known = material_names(cfg);
  std::vector<MapReader> items = root.maps("sources");
  check_unique(ctx, items, "source");
  for (std::size_t i = 0; i < items.size(); ++i) {
    const MapReader& m = items[i];
    SourceConfig s;
    s.name = m.str("name");
    names.push_back(m.str("name"));
    s.material = m.str("material");
    check_name(ctx, s.material, known, "material", m.at("material"), m.path("material"));
    s.start_s = m.number("start_s");
    if (m.variant() == "list") {
      read_granule_list(ctx, m, cfg, s);
      cfg.sources.push_back(s);
      continue;
    }
    s.region_lo = m.vec3("lo_m");
    s.region_hi = m.vec3("hi_m");
    s.vertical_cylinder = m.str("shape") == "cylinder";
    check_box(ctx, m, s.region_lo, s.region_hi, "lo_m", "hi_m");
    for (int k = 0; k < 3; ++k)
      if (s.region_lo[k] < cfg.domain_lo[k] || s.region_hi[k] > cfg.domain_hi[k]) {
        ctx.add(m.at("hi_m"), m.path("hi_m"), "the insertion box is not inside the domain (`domain.lo_m`, `domain.hi_m`): granules would be removed at once");
        break;
      }
    s.count = m.has("count") ? m.integer("count") : 0;
    s.mass_kg = m.has("mass_kg") ? m.number("mass_kg") : 0.0;
    s.packing_fraction = m.number("packing_fraction");
    s.velocity = m.vec3("velocity_m_s");
    s.allow_empty = m.boolean("allow_empty");
    s.seed = m.has("seed") ? static_cast<std::uint64_t>(m.integer("seed")) : mix_seed(cfg.seed + 1 + i);
    s.follows = m.has("follows") ? m.str("follows") : std::string();
    cfg.sources.push_back(s);
  }
}

// A source that `follows` a wall names one of the case's walls, and one that moves.
void check_source_walls(Context& ctx, const MapReader& root, const CaseConfig& cfg) {
  std::vector<MapReader> items = root.maps("sources");
  std::vector<std::string> wall_names;
  for (const WallConfig& w : cfg.walls) wall_names.push_back(w.name);
  for (std::size_t i = 0; i < cfg.sources.size() && i < items.size(); ++i) {
    const SourceConfig& s = cfg.sources[i];
    if (s.follows.empty()) continue;
    const MapReader& m = items[i];
    if (!check_name(ctx, s.follows, wall_names, "wall", m.at("follows"), m.path("follows"))) continue;
    for (const WallConfig& w : cfg.walls)
      if (w.name == s.follows && w.motion.kind == "fixed")
        ctx.add(m.at("follows"), m.path("follows"),
                "source `" + s.name + "` follows wall `" + s.follows + "`, which has no motion: leave `follows` out");
  }
}

// The motion of a wall; `area` is the wall's pressure area (m^2) for servo targets in Pa.
void read_motion(Context& ctx, const MapReader& m, MotionConfig& mc, double area) {
  mc.kind = m.variant();
  if (mc.kind == "waypoints") {
    mc.times_s = m.numbers("times_s");
    mc.positions_m = m.vec3s("positions_m");
    mc.angles_rad = m.numbers("angles_rad");
    mc.interpolation = m.str("interpolation");
    for (std::size_t i = 1; i < mc.times_s.size(); ++i)
      if (!(mc.times_s[i] > mc.times_s[i - 1])) {
        ctx.add(m.at("times_s", i), item_path(m.path("times_s"), i), "waypoint times must increase strictly");
        break;
      }
    if (!m.has("positions_m") && !m.has("angles_rad"))
      ctx.add(m.at(), m.path(), "waypoints need `positions_m` or `angles_rad`");
    if (m.has("positions_m") && mc.positions_m.size() != mc.times_s.size())
      ctx.add(m.at("positions_m"), m.path("positions_m"), "has " + std::to_string(mc.positions_m.size()) +
              " positions for " + std::to_string(mc.times_s.size()) + " times");
    if (m.has("angles_rad") && mc.angles_rad.size() != mc.times_s.size())
      ctx.add(m.at("angles_rad"), m.path("angles_rad"), "has " + std::to_string(mc.angles_rad.size()) +
              " angles for " + std::to_string(mc.times_s.size()) + " times");
  } else if (mc.kind == "stroke") {
    // The feed-shoe cycle, expanded here into linear waypoints (the engine sees only `waypoints`):
    // advance by stroke_m along the unit direction at speed_m_s from start_s, dwell dwell_s (with
    // optional oscillations of oscillation_amplitude_m back and forth at speed_m_s), return at
    // return_speed_m_s to the start pose.
    Vec3 dir = m.vec3("direction");
    check_nonzero(ctx, m, "direction");
    const double stroke = m.number("stroke_m"), speed = m.number("speed_m_s"), dwell = m.number("dwell_s");
    const double back = m.has("return_speed_m_s") ? m.number("return_speed_m_s") : speed;
    const double start = m.number("start_s");
    const int osc = static_cast<int>(m.integer("oscillations"));
    const double amp = m.number("oscillation_amplitude_m");
    if (osc > 0 && !(amp > 0))
      ctx.add(m.at(), m.path("oscillation_amplitude_m"), "`oscillations` > 0 needs `oscillation_amplitude_m` > 0");
    if (osc > 0 && amp > stroke)
      ctx.add(m.at("oscillation_amplitude_m"), m.path("oscillation_amplitude_m"),
              "the oscillation amplitude must not exceed `stroke_m` (the shoe would pass its start)");
    const double len = norm(dir);
    if (!(len > 0) || !(stroke > 0) || !(speed > 0) || !(back > 0) || !(dwell >= 0)) return;  // reported by the schema
    const Vec3 u = dir * (1.0 / len);
    const Vec3 out = u * stroke;
    mc.kind = "waypoints";
    mc.interpolation = "linear";
    mc.times_s = {start, start + stroke / speed};
    mc.positions_m = {Vec3{0, 0, 0}, out};
    if (dwell > 0) {
      mc.times_s.push_back(mc.times_s.back() + dwell);
      mc.positions_m.push_back(out);
    }
    for (int k = 0; k < osc && amp > 0; ++k)
      for (const Vec3& p : {out - u * amp, out}) {
        mc.times_s.push_back(mc.times_s.back() + amp / speed);
        mc.positions_m.push_back(p);
      }
    mc.times_s.push_back(mc.times_s.back() + stroke / back);
    mc.positions_m.push_back(Vec3{0, 0, 0});
    return;
  } else if (mc.kind == "table") {
    mc.table_file = resolve_path(ctx, m.str("file"));
    mc.interpolation = m.str("interpolation");
  } else if (mc.kind == "oscillation") {
    mc.direction = m.vec3("direction");
    check_nonzero(ctx, m, "direction");
    mc.amplitude_m = m.number("amplitude_m");
    mc.frequency_hz = m.number("frequency_Hz");
    mc.phase_rad = m.number("phase_rad");
  } else if (mc.kind == "expression") {
    mc.position_expr = {m.str("x_m"), m.str("y_m"), m.str("z_m")};
    mc.angle_expr = m.str("angle_rad");
    for (const char* k : {"x_m", "y_m", "z_m", "angle_rad"})
      if (m.str(k).empty()) ctx.add(m.at(k), m.path(k), "empty expression");
  } else if (mc.kind == "servo") {
    mc.direction = m.vec3("direction");
    check_nonzero(ctx, m, "direction");
    mc.speed_m_s = m.number("speed_m_s");
    mc.cycles = static_cast<int>(m.integer("cycles"));

    // Targets are N without a pressure area, Pa with one (the engine's convention): convert
    bool in_pa = m.has("target_high_Pa") || m.has("target_low_Pa");
    if (in_pa && !(area > 0)) {
      const char* k = m.has("target_high_Pa") ? "target_high_Pa" : "target_low_Pa";
      ctx.add(m.at(k), m.path(k), "pressure targets need the wall's `pressure_area_m2` (> 0)");
      return;
    }
    auto target = [&](const std::string& base) {
      if (m.has(base + "_Pa")) return m.number(base + "_Pa");
      double f = m.number(base + "_N");
      return area > 0 ? f / area : f;
    };
    mc.target_high = target("target_high");
    mc.target_low = target("target_low");
    if (!(mc.target_low < mc.target_high)) {
      const char* k = m.has("target_low_Pa") ? "target_low_Pa" : "target_low_N";
      ctx.add(m.at(k), m.path(k), "the low target must be below the high target");
    }
    // Approach: a speed and the load that ends it, both or neither
    const bool until = m.has("approach_until_N") || m.has("approach_until_Pa");
    const char* until_key = m.has("approach_until_Pa") ? "approach_until_Pa" : "approach_until_N";
    if (m.has("approach_speed_m_s") != until) {
      if (until)
        ctx.add(m.at(until_key), m.path(until_key), "an approach load needs `approach_speed_m_s`");
      else
        ctx.add(m.at("approach_speed_m_s"), m.path("approach_speed_m_s"),
                "an approach needs the load that ends it: `approach_until_N` or `approach_until_Pa`");
    } else if (until) {
      if (m.has("approach_until_Pa") && !(area > 0)) {
        ctx.add(m.at("approach_until_Pa"), m.path("approach_until_Pa"), "a pressure needs the wall's `pressure_area_m2` (> 0)");
        return;
      }
      mc.approach_speed_m_s = m.number("approach_speed_m_s");
      mc.approach_until = target("approach_until");
      if (!(mc.approach_until < mc.target_high))
        ctx.add(m.at(until_key), m.path(until_key), "the approach load must be below the high target");
    }
  }
  if (mc.kind == "servo_hold") {
    mc.direction = m.vec3("direction");
    check_nonzero(ctx, m, "direction");
    mc.speed_m_s = m.number("max_speed_m_s");
    mc.hold_band = m.number("band_percent") / 100.0;
    if (m.has("target_Pa") && !(area > 0)) {
      ctx.add(m.at("target_Pa"), m.path("target_Pa"), "a pressure target needs the wall's `pressure_area_m2` (> 0)");
      return;
    }
    mc.hold_target = m.has("target_Pa") ? m.number("target_Pa") : area > 0 ? m.number("target_N") / area : m.number("target_N");
  }
  if (mc.kind == "waypoints" || mc.kind == "table" || mc.kind == "expression") {
    mc.axis = m.vec3("axis");
    mc.pivot = m.vec3("pivot_m");
    check_nonzero(ctx, m, "axis");
  }
}

void read_walls(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  const std::vector<std::string> known = material_names(cfg);
  std::vector<MapReader> items = root.maps("walls");
  check_unique(ctx, items, "wall");
  for (const MapReader& m : items) {
    WallConfig w;
    w.name = m.str("name");
    w.kind = m.str("kind");
    w.material = m.str("material");
    check_name(ctx, w.material, known, "material", m.at("material"), m.path("material"));
    w.pressure_area_m2 = m.number("pressure_area_m2");
    if (w.kind == "plane") {
      w.point = m.vec3("point_m");
      w.normal = m.vec3("normal");
      check_nonzero(ctx, m, "normal");
    } else if (w.kind == "box") {
      w.lo = m.vec3("lo_m");
      w.hi = m.vec3("hi_m");
      w.open_top = m.boolean("open_top");
      check_box(ctx, m, w.lo, w.hi, "lo_m", "hi_m");
    } else if (w.kind == "cylinder") {
      w.center = m.vec3("center_m");
      w.axis = m.vec3("axis");
      w.radius_m = m.number("radius_m");
      check_nonzero(ctx, m, "axis");
    } else if (w.kind == "mesh") {
      w.file = resolve_path(ctx, m.str("file"));
      w.scale = m.number("scale");
      w.translation_m = m.vec3("translation_m");
      w.rotation_axis = m.vec3("rotation_axis");
      w.rotation_deg = m.number("rotation_deg");
      w.shell = m.boolean("shell");
      w.shell_thickness_m = m.number("shell_thickness_m");
      w.voxel_m = m.number("voxel_m");
      check_nonzero(ctx, m, "rotation_axis");
      if (w.shell && !(w.shell_thickness_m > 0))
        ctx.add(m.at("shell_thickness_m"), m.path("shell_thickness_m"), "a shell wall needs `shell_thickness_m` > 0");
    }
    read_motion(ctx, m.map("motion"), w.motion, w.pressure_area_m2);
    if (w.kind == "box" && (w.motion.kind == "servo" || w.motion.kind == "servo_hold"))
      ctx.add(m.map("motion").at("kind"), m.map("motion").path("kind"),
              "a servo needs a plane, cylinder or mesh wall (a box is six walls: make the punch a wall of its own)");
    cfg.walls.push_back(w);
  }
}

void read_stages(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  std::vector<std::string> wall_names;
  for (const WallConfig& w : cfg.walls) wall_names.push_back(w.name);
  std::vector<MapReader> items = root.maps("stages");
  check_unique(ctx, items, "stage");
  for (const MapReader& m : items) {
    StageConfig s;
    s.name = m.str("name");
    s.kind = m.str("kind");
    s.duration_s = m.has("duration_s") ? m.number("duration_s") : 0.0;
    s.max_duration_s = m.has("max_duration_s") ? m.number("max_duration_s") : 0.0;
    s.min_duration_s = m.number("min_duration_s");
    s.ke_per_granule_j = m.number("ke_per_granule_J");
    s.kn_n_m = m.opt_number("kn_N_m");
    s.servo_target_pa = m.opt_number("servo_target_Pa");
    if (s.kn_n_m && cfg.law.normal == NormalLaw::hertz)
      ctx.add(m.at("kn_N_m"), m.path("kn_N_m"), "a stage stiffness needs `contact.normal: linear` or `hysteretic` (it sets k1; k2 follows `k2_over_k1`)");
    const StageKind* kind = find_stage_kind(s.kind);  // the schema check accepted the kind

    // How the stage ends
    if (kind->needs_duration && !(s.duration_s > 0) && !(s.max_duration_s > 0))
      ctx.add(m.at(), m.path(), "stage `" + s.name + "` needs `duration_s` or `max_duration_s` (> 0)");
    if (s.ke_per_granule_j > 0 && m.has("duration_s"))
      ctx.add(m.at("ke_per_granule_J"), m.path("ke_per_granule_J"), "a stop criterion needs `max_duration_s` as its bound, not `duration_s`");
    if (s.min_duration_s > 0 && !(s.max_duration_s > 0))
      ctx.add(m.at("min_duration_s"), m.path("min_duration_s"),
              "`min_duration_s` delays a stop criterion: it needs `max_duration_s` (a stage of set length uses `duration_s`)");
    else if (s.min_duration_s > s.max_duration_s)
      ctx.add(m.at("min_duration_s"), m.path("min_duration_s"),
              "`min_duration_s` " + fmt("%.6g", s.min_duration_s) + " s is longer than `max_duration_s` " +
                  fmt("%.6g", s.max_duration_s) + " s");

    // The walls that move in it
    auto walls = m.strings("walls");
    for (std::size_t i = 0; i < walls.size(); ++i) {
      const auto& [name, w] = walls[i];
      std::string p = item_path(m.path("walls"), i);
      if (check_name(ctx, name, wall_names, "wall", w, p))
        for (const WallConfig& wc : cfg.walls)
          if (wc.name == name && wc.motion.kind == "fixed")
            ctx.add(w, p, "wall `" + name + "` has no motion (give it `motion:` with a `kind` other than `fixed`)");
      s.walls.push_back(name);
    }
    if (s.servo_target_pa) {
      bool any = false;
      for (const std::string& name : s.walls)
        for (const WallConfig& wc : cfg.walls)
          if (wc.name == name && wc.motion.kind == "servo_hold") {
            any = true;
            if (!(wc.pressure_area_m2 > 0))
              ctx.add(m.at("servo_target_Pa"), m.path("servo_target_Pa"),
                      "wall `" + name + "` has no `pressure_area_m2`: a target in Pa needs one");
          }
      if (!any)
        ctx.add(m.at("servo_target_Pa"), m.path("servo_target_Pa"),
                "the stage names no wall with a `servo_hold` motion in `walls`, so the target would set nothing");
    }
    // The kind's own keys
    kind->read(ctx, m, cfg, s);
    cfg.stages.push_back(s);
  }
}

// The observers: the standard ones from `output`, then the case's `observers` list (an entry of a
// standard kind replaces it, or with `enabled: false` removes it).
void read_observers(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  const OutputConfig& oc = cfg.output;
  const std::vector<std::string> standard{"timeseries", "vtk", "checkpoint", "summary", "plots", "wall_forces",
                                          "section_picture"};
  std::vector<ObserverConfig> list;
  for (const std::string& k : standard) {
    ObserverConfig o;
    o.kind = k;
    o.every_s = k == "timeseries" ? oc.csv_every_s : k == "vtk" ? oc.vtk_every_s : k == "checkpoint" ? oc.checkpoint_every_s : 0;
    if (k != "checkpoint" || oc.checkpoint_every_s > 0) list.push_back(o);
  }
  std::vector<std::pair<std::string, Where>> seen;
  for (const MapReader& m : root.maps("observers")) {
    ObserverConfig o;
    o.kind = m.str("kind");
    o.every_s = m.number("every_s");
    o.every_steps = m.integer("every_steps");
    const bool enabled = m.boolean("enabled");
    const ObserverKind* kind = find_observer_kind(o.kind);  // the schema check accepted the kind
    if (kind->read) kind->read(ctx, m, cfg, o);
    if (enabled && o.kind == "checkpoint" && !(o.every_s > 0) && !(o.every_steps > 0))
      ctx.add(m.at(), m.path(), "a checkpoint observer needs `every_s` or `every_steps` (> 0)");
    if (std::find(standard.begin(), standard.end(), o.kind) == standard.end()) {
      if (enabled) list.push_back(o);
      continue;
    }
    // A standard kind: once at most, in its place
    for (const auto& [k, w] : seen)
      if (k == o.kind)
        ctx.add(m.at("kind"), m.path("kind"), "observer `" + o.kind + "` is given twice (first at line " + std::to_string(w.line) + ")");
    seen.push_back({o.kind, m.at("kind")});
    auto it = std::find_if(list.begin(), list.end(), [&](const ObserverConfig& x) { return x.kind == o.kind; });
    if (it != list.end()) list.erase(it);
    if (enabled) list.push_back(o);
  }
  cfg.output.observers = list;
}

// The gas (`air`): its properties are refused without a drag law, which would leave them unused
void read_air(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  MapReader a = root.map("air");
  const std::string law = a.str("drag");
  const std::vector<std::string>& names = drag_law_names();
  const auto it = std::find(names.begin(), names.end(), law);
  if (it == names.end()) throw std::logic_error("air.drag: a value the schema let through");
  cfg.air.drag = static_cast<DragLaw>(it - names.begin());
  cfg.air.viscosity_pa_s = a.number("viscosity_Pa_s");
  cfg.air.density_kg_m3 = a.number("density_kg_m3");
  cfg.air.velocity_m_s = a.vec3("velocity_m_s");
  cfg.air.drag_correction = a.number("drag_correction");
  if (cfg.air.drag != DragLaw::none) return;
  for (const char* k : {"viscosity_Pa_s", "density_kg_m3", "velocity_m_s", "drag_correction"})
    if (a.has(k))
      ctx.add(a.at(k), a.path(k),
              std::string("`") + k + "` is used only with a drag law: add `air.drag: schiller_naumann` (or `stokes`), "
              "or leave it out (`air.drag` is `none`: no gas)");
}

void read_run_control(Context& ctx, const MapReader& root, CaseConfig& cfg) {
  MapReader o = root.map("output");
  cfg.output.dir = o.str("dir");
  if (cfg.output.dir.empty()) ctx.add(o.at("dir"), o.path("dir"), "the output folder must not be empty (`.` is the working directory)");
  cfg.output.vtk_every_s = o.number("vtk_every_s");
  cfg.output.csv_every_s = o.number("csv_every_s");
  cfg.output.checkpoint_every_s = o.number("checkpoint_every_s");

  MapReader t = root.map("time_step");
  cfg.time_step.safety = t.number("safety");
  cfg.time_step.dt_s = t.opt_number("dt_s");
  cfg.time_step.hertz_impact_speed_m_s = t.number("hertz_impact_speed_m_s");

  MapReader n = root.map("neighbour");
  cfg.neighbour.skin_m = n.opt_number("skin_m");
  cfg.neighbour.sort_every = static_cast<int>(n.integer("sort_every"));

  cfg.gravity = root.vec3("gravity_m_s2");
  read_air(ctx, root, cfg);
  cfg.seed = static_cast<std::uint64_t>(root.integer("seed"));
  cfg.coarse_grain = root.map("scale").number("coarse_grain");
}

// A mesh wall's voxel must resolve the smallest granule: a voxel larger than its radius lets granules
// fall between the samples of the distance field (0.25 typed for 0.25 mm). The radius is the simulated
// one (coarse_grain x the sieve's), the one the field is queried with.
void check_voxels(Context& ctx, const MapReader& root, const CaseConfig& cfg) {
  if (cfg.sieve.size_m.empty()) return;  // the sieve's own problem is reported
  double r_min = 0;
  try {
    r_min = 0.5 * SieveSampler(cfg.sieve, cfg.file).d_min() * cfg.coarse_grain;
  } catch (const std::exception&) {
    return;  // reported by read_sieve
  }
  for (const SourceConfig& s : cfg.sources)
    for (const GranuleSpec& g : s.granules) r_min = std::min(r_min, g.radius_m);
  std::vector<MapReader> walls = root.maps("walls");
  for (std::size_t k = 0; k < cfg.walls.size(); ++k) {
    const WallConfig& w = cfg.walls[k];
    if (w.kind != "mesh" || !(w.voxel_m > r_min)) continue;
    ctx.add(walls[k].at("voxel_m"), walls[k].path("voxel_m"),
            "the voxel (" + num(w.voxel_m) + " m) is larger than the smallest granule radius (" + num(r_min) +
                " m" + (cfg.coarse_grain != 1 ? ", coarse-grained" : "") +
                "): granules would pass between the distance-field samples; the voxel must be at most the "
                "radius (leave `voxel_m` out for a quarter of it; millimetres typed as metres?)");
  }
}

// The Hertz law needs an effective modulus for every pair: at least one of its two materials must
// be elastic (youngs_modulus_Pa > 0; 0 is a rigid material, e.g. a steel wall).
void check_hertz(Context& ctx, const MapReader& root, const CaseConfig& cfg) {
  if (cfg.law.normal != NormalLaw::hertz) return;
  auto modulus = [&](const std::string& name) {
    for (const MaterialConfig& m : cfg.materials)
      if (m.name == name) return m.youngs_modulus_pa;
    return 1.0;  // unknown names are reported elsewhere
  };
  std::vector<MapReader> pairs = root.maps("pairs");
  for (std::size_t i = 0; i < cfg.pairs.size(); ++i) {
    const PairConfig& p = cfg.pairs[i];
    if (!(modulus(p.a) > 0) && !(modulus(p.b) > 0))
      ctx.add(pairs[i].at("materials"), pairs[i].path("materials"),
              "`contact.normal: hertz` needs `youngs_modulus_Pa` > 0 on `" + p.a + "`" +
                  (p.a == p.b ? "" : " or `" + p.b + "`") + " (a material without one is rigid)");
  }
}

// Slots that cannot work together (the engine refuses them too, without a line number).
void check_law(Context& ctx, const MapReader& root, const CaseConfig& cfg) {
  MapReader c = root.map("contact");
  if (cfg.law.rolling != RollingLaw::none && cfg.law.tangential == TangentialLaw::none)
    ctx.add(c.at("rolling"), c.path("rolling"),
            "rolling resistance needs a tangential model: with `tangential: none` use `rolling: none` "
            "(a granule without tangential friction slides instead of rolling)");
}

// Every granule material needs a pair with every granule material and every wall material: without
// one, those granules would pass through each other or through the wall.
void check_pairs_cover(Context& ctx, const MapReader& root, const CaseConfig& cfg) {
  auto has_pair = [&](const std::string& a, const std::string& b) {
    for (const PairConfig& p : cfg.pairs)
      if ((p.a == a && p.b == b) || (p.a == b && p.b == a)) return true;
    return false;
  };
  auto missing = [&](const std::string& a, const std::string& b) {
    return "no contact pair for `" + a + "`-`" + b + "`: add `- {materials: [" + a + ", " + b +
           "], ...}` to `pairs`";
  };
  std::vector<MapReader> sources = root.maps("sources"), walls = root.maps("walls");
  std::set<std::pair<std::string, std::string>> reported;
  const std::vector<std::string> known = material_names(cfg);
  auto is_known = [&](const std::string& m) { return std::find(known.begin(), known.end(), m) != known.end(); };
  auto report = [&](const std::string& a, const std::string& b, const MapReader& at) {
    auto key = std::minmax(a, b);
    if (!is_known(a) || !is_known(b)) return;  // reported as unknown names
    if (has_pair(a, b) || !reported.insert({key.first, key.second}).second) return;
    ctx.add(at.at("material"), at.path("material"), missing(a, b));
  };
  // The granule materials: each source's, and those its listed granules name, with the source
  std::vector<std::pair<std::string, std::size_t>> granule;
  for (std::size_t i = 0; i < cfg.sources.size(); ++i) {
    std::set<std::string> mats;
    for (const GranuleSpec& g : cfg.sources[i].granules) mats.insert(g.material);
    if (mats.empty()) mats.insert(cfg.sources[i].material);
    for (const std::string& mname : mats) granule.push_back({mname, i});
  }
  for (std::size_t i = 0; i < granule.size(); ++i) {
    for (std::size_t j = 0; j <= i; ++j) report(granule[j].first, granule[i].first, sources[granule[i].second]);
    for (std::size_t w = 0; w < cfg.walls.size(); ++w) report(granule[i].first, cfg.walls[w].material, walls[w]);
  }
}

CaseConfig parse_root(const YAML::Node& doc, const std::string& name, const std::string& base_dir) {
  // Schema check: types, ranges, keys
  std::vector<CaseProblem> problems;
  if (doc.IsNull() || !doc.IsDefined()) throw CaseError({{name, 0, 0, "", "the case file is empty"}});
  validate_node(doc, case_schema(), name, "", problems);
  if (!problems.empty()) throw CaseError(problems);

  // Fill the config, with the semantic checks
  Context ctx{name, fs::absolute(fs::path(base_dir.empty() ? "." : base_dir)).lexically_normal().string(), {}};
  MapReader root(doc, case_schema(), "", {});
  CaseConfig cfg;
  cfg.file = name;
  read_run_control(ctx, root, cfg);
  read_materials(ctx, root, cfg);
  read_contact(root, cfg);
  read_pairs(ctx, root, cfg);
  read_sieve(ctx, root, cfg);
  read_domain(ctx, root, cfg);
  std::vector<std::string> source_names;
  read_sources(ctx, root, cfg, source_names);
  read_walls(ctx, root, cfg);
  check_source_walls(ctx, root, cfg);
  read_stages(ctx, root, cfg);
  read_observers(ctx, root, cfg);
  check_law(ctx, root, cfg);
  check_hertz(ctx, root, cfg);
  check_voxels(ctx, root, cfg);
  check_pairs_cover(ctx, root, cfg);
  if (!ctx.problems.empty()) throw CaseError(ctx.problems);
  return cfg;
}

}  // namespace

YAML::Node parse_yaml_document(const std::string& yaml, const std::string& name_for_messages) {
  try {
    bool stuck = false;
    const std::vector<YAML::Mark> starts = document_starts(yaml, stuck);
    if (stuck) {
      const YAML::Mark& m = starts.back();
      const char c = m.pos >= 0 && (std::size_t)m.pos < yaml.size() ? yaml[m.pos] : ' ';
      throw CaseError({{name_for_messages, m.line + 1, m.column + 1, "",
                        std::string("YAML syntax error: unexpected ") +
                            (std::isprint((unsigned char)c) ? std::string("'") + c + "'" : std::string("character")) +
                            " where a value or a key should start"}});
    }
    // One document: a second one would be silently ignored otherwise
    if (starts.size() > 1)
      throw CaseError({{name_for_messages, starts[1].line + 1, starts[1].column + 1, "",
                        "the file holds " + std::to_string(starts.size()) + " YAML documents (`---`); one is expected"}});
    return YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    int line = e.mark.is_null() ? 0 : e.mark.line + 1, col = e.mark.is_null() ? 0 : e.mark.column + 1;
    throw CaseError({{name_for_messages, line, col, "", "YAML syntax error: " + e.msg}});
  }
}

CaseConfig load_case_from_string(const std::string& yaml, const std::string& name_for_messages,
                                 const std::string& base_dir) {
  return load_case_from_string(yaml, name_for_messages, base_dir, {});
}

CaseConfig load_case_from_string(const std::string& yaml, const std::string& name_for_messages,
                                 const std::string& base_dir, const std::vector<std::string>& overrides) {
  std::vector<Override> sets;
  std::vector<CaseProblem> set_problems;
  for (const std::string& a : overrides) {
    try {
      sets.push_back(parse_override(a));
    } catch (const CaseError& e) {
      set_problems.insert(set_problems.end(), e.problems().begin(), e.problems().end());
    }
  }
  // Overrides, then the checks of the file: every problem at once (the key paths refused first)
  YAML::Node root = parse_yaml_document(yaml, name_for_messages);
  apply_overrides(root, sets, case_schema(), set_problems);
  CaseConfig cfg;
  try {
    cfg = parse_root(root, name_for_messages, base_dir);
  } catch (const CaseError& e) {
    if (sets.empty() && set_problems.empty()) throw;
    std::vector<CaseProblem> all = attribute_to_overrides(e.problems(), sets);
    all.insert(all.begin(), set_problems.begin(), set_problems.end());
    throw CaseError(all);
  }
  if (!set_problems.empty()) throw CaseError(set_problems);
  // The case holds real-granule values; the simulation runs the coarse-grained ones (scale.h)
  return apply_scale(cfg);
}

CaseConfig load_case(const std::string& path) { return load_case(path, {}); }

std::string read_yaml_input(const std::string& path, const std::string& what) {
  try {
    return read_input_file(path, what, kMaxCaseFileBytes);
  } catch (const InputFileError& e) {
    // "PATH: cannot read the case file: PATH (the case file): why" would say the path twice
    std::string why = e.what();
    const std::string head = path + " (" + what + "): ";
    if (why.compare(0, head.size(), head) == 0) why = why.substr(head.size());
    throw CaseError({{path, 0, 0, "", "cannot read " + what + ": " + why}});
  }
}

CaseConfig load_case(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = read_yaml_input(path, "the case file");
  fs::path folder = fs::absolute(fs::path(path)).parent_path();
  return load_case_from_string(text, path, folder.string(), overrides);
}

}  // namespace tiledem
