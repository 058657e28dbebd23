// The skip of far wall candidates (MeshWall::query_memo): the bound it rests on, checked on a die field
// at its edges and corners, the cell cache, and whole runs with and without the skip that must agree
// bit for bit, first contact included.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include "helpers.h"
#include "mesh_generate.h"
#include "mesh_wall.h"
#include "mesh_io.h"
#include "motion_profiles.h"

using namespace tiledem;
using namespace tiledem::test;

namespace {

const double kR = 0.5e-3, kRho = 2000, kKn = 1e4;

// A 20 x 10 mm pocket, 4 mm deep (floor z = 0, rim z = 4 mm), voxel r/2: edges and corners within reach.
std::shared_ptr<const DistanceField> die_field() {
  BoxCavityParams p;
  p.length_x_m = 0.020;
  p.width_y_m = 0.010;
  p.depth_m = 0.004;
  p.wall_m = 0.004;
  p.base_m = 0.003;
  SdfOptions o;
  o.voxel_m = kR / 2;
  o.half_band_voxels = half_band_voxels_for(o.voxel_m, kR, 1.5e-3);
  o.interior_band_voxels = 4;
  static std::shared_ptr<const DistanceField> f = std::make_shared<const DistanceField>(box_cavity(p), o);
  return f;
}

bool same(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Run {
  std::vector<Vec3> x, v, f_die, f_plane;  // per step: granule 0's position, velocity; wall forces
  int first_die = -1, first_plane = -1;   // first step with a force on the die / the plane
  std::int64_t queries = 0, skipped = 0;
};

// Three granules: one falls onto the die floor, one flies at the plane x = 9 mm (a side of the
// pocket is at x = 10 mm: it is the die's own wall behind the plane), one sits still while the die,
// moving up at 0.1 m/s, comes to it from below (the skip works in the wall's body frame). No gravity:
// contact times are analytic.
Run run(bool skip, int steps) {
  ContactLawConfig l = law();
  Engine eng = [&] {
    ContactModel m = ContactModel::single(l, linear_pair(kKn, 0.5, 0.3), kRho);
    int wall = m.add_material("wall", 0);
    m.set_pair(0, wall, linear_pair(kKn, 0.5, 0.3));
    EngineSettings s;
    s.skin = 1.0e-3;
    s.gravity = {0, 0, 0};
    s.skip_far_wall_samples = skip;
    s.domain_lo = {-0.02, -0.02, -0.02};
    s.domain_hi = {0.02, 0.02, 0.02};
    return Engine(std::move(m), s);
  }();
  auto die = std::make_unique<MeshWall>(die_field());
  die->set_material(1);
  die->set_name("die");
  die->set_motion(std::make_unique<ScriptedMotion>(std::make_shared<Translation>(Vec3{}, Vec3{0, 0, 0.1})));
  die->set_active(true, 0.0);
  eng.add_wall(std::move(die));
  auto plane = std::make_unique<PlaneWall>(Vec3{9e-3, 0, 0}, Vec3{-1, 0, 0});
  plane->set_material(1);
  plane->set_name("plane");
  eng.add_wall(std::move(plane));
  eng.add_granule({-3e-3, 0, 2.3e-3}, kR, 0);   // 1.8 mm above the floor (gap), falls at 0.3 m/s
  eng.add_granule({6e-3, 1e-3, 2.0e-3}, kR, 0);  // 2.5 mm from the plane, flies at 0.25 m/s
  eng.add_granule({-6e-3, -2e-3, 1.6e-3}, kR, 0); // at rest, 1.1 mm above the rising floor
  eng.particles().v[0] = {0, 0, -0.3};
  eng.particles().v[1] = {0.25, 0, 0};
  eng.set_time_step(M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn) / 50);
  Run r;
  for (int k = 0; k < steps; ++k) {
    eng.step();
    r.x.push_back(eng.particles().x[0]);
    r.v.push_back(eng.particles().v[2]);
    r.f_die.push_back(eng.walls()[0]->force());
    r.f_plane.push_back(eng.walls()[1]->force());
    if (r.first_die < 0 && norm(eng.walls()[0]->force()) > 0) r.first_die = k;
    if (r.first_plane < 0 && norm(eng.walls()[1]->force()) > 0) r.first_plane = k;
  }
  r.queries = eng.wall_queries();
  r.skipped = eng.wall_queries_skipped();
  return r;
}

}  // namespace

TEST_CASE("the die field's samples obey the skip's bound at faces, edges and corners", "[wall][mesh][skip]") {
  // MeshWall::query_memo skips a sample when |b1 - b0|_1 + slack < dist(b0) - r - range; it rests on
  // |phi(b1) - phi(b0)| <= |b1 - b0|_1 + slack for any two points where the sample succeeds (the
  // trilinear interpolant of exact distances, mesh_wall.h). Checked here on 200 000 pairs of points
  // near the rim edges, the pocket's corners and faces, up to 3 voxels apart (the skip's margins are
  // up to the band), and the bound must be tight to within the slack somewhere (on a face, along its
  // normal: |dphi| = |dz| exactly), so a looser claim would not pass unnoticed.
  const auto field = die_field();
  const MeshWall wall(field);
  const double h = field->voxel_size(), slack = wall.skip_slack_m();
  REQUIRE(slack > 0);
  REQUIRE(slack < 1e-4 * h);  // 1e-6 (band + 2) voxels, the band ~10 voxels here: far below any margin
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  // Sites: rim edge (x = 10 mm, z = 4 mm), rim corner (10, 5, 4) mm, floor corner (10, 5, 0) mm,
  // floor face, side face
  const Vec3 sites[] = {{10e-3, 0, 4e-3}, {10e-3, 5e-3, 4e-3}, {10e-3, 5e-3, 0}, {0, 0, 0}, {10e-3, 0, 2e-3}};
  int pairs = 0;
  double worst = -1, tight = 0;
  for (const Vec3& s : sites)
    for (int k = 0; k < 40000; ++k) {
      const Vec3 b0 = s + 4 * h * Vec3{u(rng), u(rng), u(rng)};
      const Vec3 b1 = b0 + 3 * h * Vec3{u(rng), u(rng), u(rng)};
      double p0, p1;
      Vec3 n0, n1;
      if (!field->sample(b0, p0, n0) || !field->sample(b1, p1, n1)) continue;
      ++pairs;
      const double l1 = std::fabs(b1.x - b0.x) + std::fabs(b1.y - b0.y) + std::fabs(b1.z - b0.z);
      worst = std::max(worst, std::fabs(p1 - p0) - l1);
      tight = std::max(tight, std::fabs(p1 - p0) / l1);
    }
  CHECK(pairs > 100000);
  CHECK(worst <= slack);
  CHECK(tight > 0.99);
}

TEST_CASE("a sample through the cell cache is the sample without it, bit for bit", "[wall][mesh][skip]") {
  // DistanceField::sample with a cell reads the 8 voxel values from the cell while the point stays in
  // it: a point creeping past the rim edge and through leaf boundaries (every 8 voxels) must give the
  // same value and normal as the uncached sample at every step, and the cache must be used.
  const auto field = die_field();
  SdfCell cell;
  int reused = 0, ok = 0;
  const Vec3 start{4e-3, 2e-3, 5e-3}, step{2.1e-6, 1.3e-6, -1.7e-6};
  for (int k = 0; k < 3000; ++k) {
    const Vec3 p = start + double(k) * step;
    double a, b;
    Vec3 na, nb;
    const SdfCell before = cell;
    const bool oa = field->sample(p, a, na), ob = field->sample(p, b, nb, cell);
    REQUIRE(oa == ob);
    if (!oa) continue;
    ++ok;
    REQUIRE(std::memcmp(&a, &b, sizeof a) == 0);
    REQUIRE(same(na, nb));
    reused += before.valid && before.i == cell.i && before.j == cell.j && before.k == cell.k;
  }
  // The path (6.3, 3.9, 5.1 mm at 0.25 mm voxels) crosses about 61 cell faces: every other sample in
  // the band reuses its cell
  CHECK(ok > 2000);
  CHECK(reused >= ok - 70);
}

TEST_CASE("runs with and without the skip are the same bit for bit, first contacts included", "[wall][mesh][skip]") {
  const int steps = 20000;  // 12.8 ms: past the last first contact (11 ms)
  const Run a = run(false, steps), b = run(true, steps);
  REQUIRE(a.x.size() == b.x.size());
  for (int k = 0; k < steps; ++k) {
    INFO("step " << k);
    REQUIRE(same(a.x[k], b.x[k]));
    REQUIRE(same(a.v[k], b.v[k]));
    REQUIRE(same(a.f_die[k], b.f_die[k]));
    REQUIRE(same(a.f_plane[k], b.f_plane[k]));
  }
  CHECK(b.first_die == a.first_die);
  CHECK(b.first_plane == a.first_plane);
  // The contacts happen when the analytic approach says: the falling granule meets the rising floor
  // first (gap 1.8 mm closing at 0.3 + 0.1 m/s: 4.5 ms; the resting one at 11 ms), the flying one the
  // plane at 10 ms (gap 2.5 mm at 0.25 m/s). The floor is a face of the die, exact in the field to
  // float precision: the first step with a force is the one whose end lies past the analytic time,
  // to within a step.
  const double dt = M_PI * std::sqrt(sphere_mass(kR, kRho) / kKn) / 50;
  CHECK(std::fabs((a.first_die + 1) * dt - 1.8e-3 / 0.4) <= 1.01 * dt);
  CHECK(std::fabs((a.first_plane + 1) * dt - 2.5e-3 / 0.25) <= 1.01 * dt);
  CHECK(a.skipped == 0);
  CHECK(b.queries == a.queries);
  // The skip did work: most of the approach is far from the die (each granule's mesh candidate)
  CHECK(b.skipped > b.queries / 5);
}

// ---- The voxel the press case needs (a measurement; run by hand: test_engine "[.press_voxel]") -------

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double den = 1 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

double exact_distance(const TriMesh& m, const Vec3& p) {
  double best = 1e300;
  for (const auto& t : m.triangles)
    best = std::min(best, norm(p - closest_on_triangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]])));
  return best;
}

struct ErrStats {
  double lo = 1e300, hi = -1e300, sum2 = 0;
  int n = 0;
  void add(double e) { lo = std::min(lo, e), hi = std::max(hi, e), sum2 += e * e, ++n; }
};

}  // namespace

TEST_CASE("press case: distance-field error where granules touch the die and the shoe, two voxels", "[.press_voxel]") {
  // cases/press/tile_fill.yaml: die tile_die.stl (pocket x in [-0.30, 0.30], y in [-0.15, 0.15], floor
  // z = 0, top z = 0.020), shoe feed_shoe.stl (a shell, 3 mm thick) at (0, -0.323, 0.0217); simulated
  // radii 1.4-4.2 mm (r_min 1.4 mm, mass-mean 2.35 mm), skin 1.05 mm. Error = field distance - exact
  // distance to the mesh (brute force over its triangles), at granule centres in contact (distance r
  // from the surface: rho = r from a convex edge, on the bisector of a concave one), random along the
  // edge, for r = r_min and the mass-mean, at the case's voxel (1.4 mm) and twice it.
  const std::string root = TILEDEM_SOURCE_DIR;
  const TriMesh die = load_mesh(root + "/assets/meshes/tile_die.stl");
  MeshPlacement sp;
  sp.translation_m = {0, -0.323, 0.0217};
  const TriMesh shoe = load_mesh(root + "/assets/meshes/feed_shoe.stl", sp);
  const double r_max = 4.2e-3, range = 1.05e-3 + 0.42e-3, t = 3e-3;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u01(0, 1);
  for (double h : {1.4e-3, 2.8e-3}) {
    SdfOptions od;
    od.voxel_m = h;
    od.half_band_voxels = half_band_voxels_for(h, r_max, range);
    od.interior_band_voxels = std::min(od.half_band_voxels, 4.0);
    const DistanceField fd(die, od);
    SdfOptions os = od;
    os.shell = true;
    os.thickness_m = t;
    os.half_band_voxels = half_band_voxels_for(h, r_max, range, t);
    const DistanceField fs(shoe, os);
    for (double r : {1.4e-3, 2.35e-3}) {
      // 1: die rim, the convex edge y = 0.15, z = 0.02 (wedge from +z to -y); 2: die floor edge y = 0.15,
      // z = 0 (concave: bisector and +-30 deg); 3: pocket corner edge x = 0.3, y = 0.15 (concave,
      // vertical); 4: the die table far from edges (face); 5: the shoe's front plate's lower edge
      // (y = -0.153 mid-plane, z = 0.0217; a half-cylinder of radius t/2 around the sheet's edge)
      for (int site = 1; site <= 5; ++site) {
        ErrStats e;
        for (int k = 0; k < 4000; ++k) {
          const double s = -0.25 + 0.5 * u01(rng);  // along the edge, m
          Vec3 p;
          if (site == 1) {
            const double th = 0.5 * M_PI * u01(rng);
            p = {s, 0.15 - r * std::sin(th), 0.02 + r * std::cos(th)};
          } else if (site == 2) {
            const double th = M_PI / 4 + (u01(rng) - 0.5) * M_PI / 3;
            p = {s, 0.15 - r * std::sqrt(2.0) * std::cos(th), r * std::sqrt(2.0) * std::sin(th)};
          } else if (site == 3) {
            const double th = M_PI / 4 + (u01(rng) - 0.5) * M_PI / 3;
            p = {0.3 - r * std::sqrt(2.0) * std::cos(th), 0.15 - r * std::sqrt(2.0) * std::sin(th), 0.002 + 0.016 * u01(rng)};
          } else if (site == 4) {
            p = {s, -0.3 + 0.1 * u01(rng), 0.02 + r};
          } else {
            const double th = M_PI * u01(rng);
            p = {s, -0.153 + (0.5 * t + r) * std::cos(th), 0.0217 - (0.5 * t + r) * std::sin(th)};
          }
          const bool on_shoe = site == 5;
          const DistanceField& f = on_shoe ? fs : fd;
          double phi;  // both fields are built on the placed meshes, as the runner builds them
          Vec3 n;
          if (!f.sample(p, phi, n)) continue;
          const double exact = exact_distance(on_shoe ? shoe : die, p) - (on_shoe ? 0.5 * t : 0.0);
          e.add(phi - (on_shoe ? 0.5 * t : 0.0) - exact);
        }
        std::printf("voxel %.1f mm  r %.2f mm  site %d: %d samples, error %+.3f .. %+.3f mm (rms %.3f mm), "
                    "%+.3f .. %+.3f r_min\n", h * 1e3, r * 1e3, site, e.n, e.lo * 1e3, e.hi * 1e3,
                    std::sqrt(e.sum2 / std::max(1, e.n)) * 1e3, e.lo / 1.4e-3, e.hi / 1.4e-3);
      }
    }
    std::printf("voxel %.1f mm: die field %.1f MiB (%llu voxels), shoe field %.1f MiB\n", h * 1e3,
                fd.memory_bytes() / 1048576.0, (unsigned long long)fd.active_voxels(), fs.memory_bytes() / 1048576.0);
  }
}
