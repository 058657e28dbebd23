// A bed poured into a box settles to the packing fraction and coordination number published for
// frictional spheres.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "helpers.h"
#include "insertion.h"

using namespace tiledem;
using namespace tiledem::test;

TEST_CASE("poured frictional bed: packing fraction and coordination in the published range", "[packing][slow]") {
  // 2000 spheres of 1 mm +- 5 %, mu = 0.5, e = 0.5, poured at 0.5 m/s into a 11 x 11 mm box. A soft spring
  // (k_n = 2000 N/m) keeps dt large; the overlap under the bed's own weight stays below 1e-4 d, so
  // the packing does not depend on k (Silbert et al. 2002 use the same reasoning).
  const double d = 1e-3, side = 11e-3;
  Engine eng = make_engine(law(), linear_pair(2000, 0.5, 0.5), 2000, 0.1e-3, {0, 0, -9.81});
  add_box_walls(eng.walls(), {0, 0, 0}, {side, side, 1}, 1, "box_", true);
  eng.invalidate();
  SieveCurve sc;
  sc.size_m = {0.95 * d, 1.05 * d};
  sc.passing = {0, 1};
  SieveSampler sizes(sc, "test");
  std::mt19937_64 rng(5);
  InsertRequest req;
  req.lo = {0, 0, 0};
  req.hi = {side, side, 42e-3};
  req.attempts_per_granule = 2000;
  req.count = 2000;
  req.velocity = {0, 0, -0.5};
  req.max_packing = 0.3;
  InsertResult ins = insert_random(eng, sizes, req, rng);
  REQUIRE(ins.complete);
  eng.set_time_step(eng.time_step_info().contact_time / 20);
  // Pour until at rest: mean kinetic energy per granule below 1e-3 of m g d
  const double mgd = sphere_mass(0.5 * d, 2000) * 9.81 * d;
  double t_end = 0;
  for (int k = 0; k < 400; ++k) {
    eng.run(500);
    if (eng.time() > 0.05 && eng.kinetic_energy() / eng.particles().size() < 1e-3 * mgd) {
      t_end = eng.time();
      break;
    }
  }
  REQUIRE(t_end > 0);
  // Interior: 2 d from the side walls and the floor, below 70 % of the bed height
  const auto& p = eng.particles();
  double ztop = 0;
  for (const auto& x : p.x) ztop = std::max(ztop, x.z);
  const double lo = 2 * d, hi = side - 2 * d, zlo = 2 * d, zhi = 0.7 * ztop;
  double solid = 0, z = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    if (x.x > lo && x.x < hi && x.y > lo && x.y < hi && x.z > zlo && x.z < zhi) {
      solid += 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3);
      z += p.coordination[i];
      ++n;
    }
  }
  REQUIRE(n > 200);
  double phi = solid / ((hi - lo) * (hi - lo) * (zhi - zlo));
  double coord = z / n;
  INFO("phi = " << phi << ", Z = " << coord << ", settled at t = " << t_end << " s, n = " << n);
  // Silbert et al., Phys. Rev. E 65, 031304 (2002), poured packings: mu = 0.5 gives phi ~ 0.59-0.60
  // and Z ~ 4.5-4.9 (between mu -> inf: 0.55, 4 and mu = 0: 0.64, 6). The counting window cuts
  // spheres at its faces (+-0.02 in phi for this window size), so the band is 0.56-0.63 and
  // Z 4.0-5.5 (rattlers included).
  CHECK(phi > 0.56);
  CHECK(phi < 0.63);
  CHECK(coord > 4.0);
  CHECK(coord < 5.5);
}
