// Generated equipment meshes: boxes built face by face, round parts revolved from (r, z) profiles.
#include "mesh_generate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "vec3.h"

namespace tiledem {
namespace {

constexpr double kPi = 3.14159265358979323846;

void require_positive(double v, const char* name) {
  if (!(v > 0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(name) + " must be finite and > 0 (got " + std::to_string(v) + ")");
}
void require_segments(int n, const char* name) {
  if (n < 3) throw std::invalid_argument(std::string(name) + " must be at least 3 (got " + std::to_string(n) + ")");
}

// Triangle soup builder with shared vertices.
struct Builder {
  TriMesh mesh;
  int add(const Vec3& p) {
    mesh.vertices.push_back(p);
    return int(mesh.vertices.size()) - 1;
  }
  void tri(int a, int b, int c) { mesh.triangles.push_back({a, b, c}); }
  // Planar convex quad a-b-c-d, counter-clockwise seen from the side its normal faces.
  void quad(int a, int b, int c, int d) {
    tri(a, b, c);
    tri(a, c, d);
  }
};

// A point of a revolution profile: radius r >= 0 (r = 0: on the axis) and height z, m.
struct RZ {
  double r, z;
};

// Revolve a profile about the z axis with `n` segments, vertices at angles 2 pi j / n. A closed
// profile (last point joined to the first) must run counter-clockwise in the (r, z) half-plane, r to
// the right and z up: the solid is then closed and outward-oriented. For an open profile the normals
// face (dz, -dr) of each profile step, i.e. towards the axis for a profile running downwards. Profile
// points on the axis become one vertex (fans); a profile step along the axis adds no faces.
TriMesh revolve(const std::vector<RZ>& profile, bool closed, int n) {
  Builder b;
  std::vector<double> c(n), s(n);
  for (int j = 0; j < n; ++j) {
    c[j] = std::cos(2 * kPi * j / n);
    s[j] = std::sin(2 * kPi * j / n);
  }
  // ring[i][j]: vertex of profile point i at angle j (one shared vertex for axis points)
  std::vector<std::vector<int>> ring(profile.size());
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const RZ& p = profile[i];
    if (p.r == 0) {
      ring[i].assign(n, b.add({0, 0, p.z}));
    } else {
      for (int j = 0; j < n; ++j) ring[i].push_back(b.add({p.r * c[j], p.r * s[j], p.z}));
    }
  }
  const std::size_t steps = closed ? profile.size() : profile.size() - 1;
  for (std::size_t i = 0; i < steps; ++i) {
    const std::size_t i1 = (i + 1) % profile.size();
    const bool axis0 = profile[i].r == 0, axis1 = profile[i1].r == 0;
    if (axis0 && axis1) continue;
    for (int j = 0; j < n; ++j) {
      const int j1 = (j + 1) % n;
      const int A = ring[i][j], D = ring[i][j1], C = ring[i1][j1], B = ring[i1][j];
      if (axis0) {
        b.tri(A, C, B);
      } else if (axis1) {
        b.tri(A, D, C);
      } else {
        b.quad(A, D, C, B);
      }
    }
  }
  return b.mesh;
}

// Axis-aligned box from lo to hi (closed, outward).
TriMesh box(const Vec3& lo, const Vec3& hi) {
  Builder b;
  int v[8];
  for (int k = 0; k < 8; ++k) v[k] = b.add({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  b.quad(v[0], v[2], v[3], v[1]);  // z = lo (normal -z)
  b.quad(v[4], v[5], v[7], v[6]);  // z = hi
  b.quad(v[0], v[1], v[5], v[4]);  // y = lo
  b.quad(v[2], v[6], v[7], v[3]);  // y = hi
  b.quad(v[0], v[4], v[6], v[2]);  // x = lo
  b.quad(v[1], v[3], v[7], v[5]);  // x = hi
  return b.mesh;
}

}  // namespace

TriMesh box_cavity(const BoxCavityParams& p) {
  require_positive(p.length_x_m, "box_cavity length_x_m");
  require_positive(p.width_y_m, "box_cavity width_y_m");
  require_positive(p.depth_m, "box_cavity depth_m");
  require_positive(p.wall_m, "box_cavity wall_m");
  require_positive(p.base_m, "box_cavity base_m");
  const double x = p.length_x_m / 2, y = p.width_y_m / 2, X = x + p.wall_m, Y = y + p.wall_m;
  Builder b;
  // Corner rings, counter-clockwise seen from above: outer bottom, outer top, inner top, inner bottom
  int ob[4], ot[4], it[4], ib[4];
  const double cx[4] = {-1, 1, 1, -1}, cy[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k) ob[k] = b.add({cx[k] * X, cy[k] * Y, -p.base_m});
  for (int k = 0; k < 4; ++k) ot[k] = b.add({cx[k] * X, cy[k] * Y, p.depth_m});
  for (int k = 0; k < 4; ++k) it[k] = b.add({cx[k] * x, cy[k] * y, p.depth_m});
  for (int k = 0; k < 4; ++k) ib[k] = b.add({cx[k] * x, cy[k] * y, 0});
  // Block underside (-z), outer sides (outward), rim (+z), pocket walls (towards the axis), floor (+z)
  b.quad(ob[0], ob[3], ob[2], ob[1]);
  for (int k = 0; k < 4; ++k) {
    const int k1 = (k + 1) % 4;
    b.quad(ob[k], ob[k1], ot[k1], ot[k]);
    b.quad(ot[k], ot[k1], it[k1], it[k]);
    b.quad(ib[k], it[k], it[k1], ib[k1]);
  }
  b.quad(ib[0], ib[1], ib[2], ib[3]);
  return b.mesh;
}

TriMesh multi_cavity_die(const MultiCavityDieParams& p) {
  require_positive(p.base_m, "multi_cavity_die base_m");
  if (p.pockets.empty()) throw std::invalid_argument("multi_cavity_die pockets: none given");
  if (!(p.x_hi_m > p.x_lo_m) || !(p.y_hi_m > p.y_lo_m))
    throw std::invalid_argument("multi_cavity_die: the block's footprint is empty (x_hi_m > x_lo_m and y_hi_m > y_lo_m needed)");
  double top = 0;
  for (std::size_t i = 0; i < p.pockets.size(); ++i) {
    const DiePocket& q = p.pockets[i];
    const std::string n = "multi_cavity_die pockets[" + std::to_string(i) + "]";
    require_positive(q.depth_m, (n + " depth_m").c_str());
    require_positive(q.x_hi_m - q.x_lo_m, (n + " x_hi_m - x_lo_m").c_str());
    require_positive(q.y_hi_m - q.y_lo_m, (n + " y_hi_m - y_lo_m").c_str());
    if (!(q.x_lo_m > p.x_lo_m && q.x_hi_m < p.x_hi_m && q.y_lo_m > p.y_lo_m && q.y_hi_m < p.y_hi_m))
      throw std::invalid_argument(n + " does not lie inside the block with material around it");
    for (std::size_t k = 0; k < i; ++k) {
      const DiePocket& o = p.pockets[k];
      if (q.x_lo_m <= o.x_hi_m && o.x_lo_m <= q.x_hi_m && q.y_lo_m <= o.y_hi_m && o.y_lo_m <= q.y_hi_m)
        throw std::invalid_argument(n + " overlaps or touches pockets[" + std::to_string(k) + "]");
    }
    top = std::max(top, q.depth_m);
  }
  // The grid of every edge: cell (i, j) spans xs[i]..xs[i+1], ys[j]..ys[j+1]; it is either a pocket's
  // opening or a piece of the top face.
  std::vector<double> xs{p.x_lo_m, p.x_hi_m}, ys{p.y_lo_m, p.y_hi_m};
  for (const DiePocket& q : p.pockets) xs.insert(xs.end(), {q.x_lo_m, q.x_hi_m}), ys.insert(ys.end(), {q.y_lo_m, q.y_hi_m});
  std::sort(xs.begin(), xs.end());
  std::sort(ys.begin(), ys.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  const int nx = int(xs.size()), ny = int(ys.size());
  auto index_of = [](const std::vector<double>& v, double a) { return int(std::lower_bound(v.begin(), v.end(), a) - v.begin()); };
  // The pocket that holds cell (i, j), or -1
  auto pocket_of = [&](int i, int j) {
    const double cx = 0.5 * (xs[i] + xs[i + 1]), cy = 0.5 * (ys[j] + ys[j + 1]);
    for (std::size_t k = 0; k < p.pockets.size(); ++k) {
      const DiePocket& q = p.pockets[k];
      if (cx > q.x_lo_m && cx < q.x_hi_m && cy > q.y_lo_m && cy < q.y_hi_m) return int(k);
    }
    return -1;
  };
  Builder b;
  // Vertices of the grid at height z, made when first used: one map per level (top, bottom, each floor)
  std::vector<std::map<int, int>> level(p.pockets.size() + 2);
  auto node = [&](std::size_t lv, int i, int j, double z) {
    auto [it, fresh] = level[lv].try_emplace(j * nx + i, -1);
    if (fresh) it->second = b.add({xs[i], ys[j], z});
    return it->second;
  };
  const std::size_t TOP = p.pockets.size(), BOTTOM = TOP + 1;
  const double bottom = -p.base_m;
  auto T = [&](int i, int j) { return node(TOP, i, j, top); };
  auto B = [&](int i, int j) { return node(BOTTOM, i, j, bottom); };
  auto F = [&](int k, int i, int j) { return node(std::size_t(k), i, j, top - p.pockets[k].depth_m); };
  // Top face (+z) and pocket floors (+z), underside (-z), cell by cell
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int k = pocket_of(i, j);
      if (k < 0) b.quad(T(i, j), T(i + 1, j), T(i + 1, j + 1), T(i, j + 1));
      else b.quad(F(k, i, j), F(k, i + 1, j), F(k, i + 1, j + 1), F(k, i, j + 1));
      b.quad(B(i, j), B(i, j + 1), B(i + 1, j + 1), B(i + 1, j));
    }
  // The block's sides (outward), each segment of the perimeter, counter-clockwise seen from above
  auto side = [&](int i0, int j0, int i1, int j1) { b.quad(B(i0, j0), B(i1, j1), T(i1, j1), T(i0, j0)); };
  for (int i = 0; i + 1 < nx; ++i) side(i, 0, i + 1, 0), side(i + 1, ny - 1, i, ny - 1);
  for (int j = 0; j + 1 < ny; ++j) side(nx - 1, j, nx - 1, j + 1), side(0, j + 1, 0, j);
  // Each pocket's walls (normals into the pocket), its perimeter counter-clockwise seen from above
  for (std::size_t k = 0; k < p.pockets.size(); ++k) {
    const DiePocket& q = p.pockets[k];
    const int i0 = index_of(xs, q.x_lo_m), i1 = index_of(xs, q.x_hi_m), j0 = index_of(ys, q.y_lo_m), j1 = index_of(ys, q.y_hi_m);
    const int kk = int(k);
    auto wall = [&](int a0, int b0, int a1, int b1) { b.quad(F(kk, a0, b0), T(a0, b0), T(a1, b1), F(kk, a1, b1)); };
    for (int i = i0; i < i1; ++i) wall(i, j0, i + 1, j0), wall(i + 1, j1, i, j1);
    for (int j = j0; j < j1; ++j) wall(i1, j, i1, j + 1), wall(i0, j + 1, i0, j);
  }
  return b.mesh;
}

TriMesh cylinder_die(const CylinderDieParams& p) {
  require_positive(p.inner_diameter_m, "cylinder_die inner_diameter_m");
  require_positive(p.depth_m, "cylinder_die depth_m");
  require_positive(p.wall_m, "cylinder_die wall_m");
  require_positive(p.base_m, "cylinder_die base_m");
  require_segments(p.segments, "cylinder_die segments");
  const double r = p.inner_diameter_m / 2, R = r + p.wall_m;
  return revolve({{0, -p.base_m}, {R, -p.base_m}, {R, p.depth_m}, {r, p.depth_m}, {r, 0}, {0, 0}}, true,
                 p.segments);
}

TriMesh punch(const CylinderDieParams& die, const PunchParams& p) {
  require_positive(die.inner_diameter_m, "punch: die inner_diameter_m");
  require_segments(die.segments, "punch: die segments");
  require_positive(p.radial_clearance_m, "punch radial_clearance_m");
  require_positive(p.length_m, "punch length_m");
  const double r_bore = die.inner_diameter_m / 2, r = r_bore - p.radial_clearance_m;
  // The punch polygon must stay inside the bore polygon at any relative rotation: its vertex radius
  // below the bore's inradius
  if (!(r > 0) || !(r < r_bore * std::cos(kPi / die.segments)))
    throw std::invalid_argument("punch radial_clearance_m " + std::to_string(p.radial_clearance_m) +
                                " m is too small for a " + std::to_string(die.segments) +
                                "-sided bore: it needs more than r (1 - cos(pi/n)) = " +
                                std::to_string(r_bore * (1 - std::cos(kPi / die.segments))) + " m (or is >= r)");
  return revolve({{0, 0}, {r, 0}, {r, p.length_m}, {0, p.length_m}}, true, die.segments);
}

TriMesh feed_shoe(const FeedShoeParams& p) {
  require_positive(p.length_x_m, "feed_shoe length_x_m");
  require_positive(p.width_y_m, "feed_shoe width_y_m");
  require_positive(p.height_m, "feed_shoe height_m");
  const double x = p.length_x_m / 2, y = p.width_y_m / 2;
  const double cx[4] = {-1, 1, 1, -1}, cy[4] = {-1, -1, 1, 1};
  Builder b;
  int lo[4], hi[4];
  for (int k = 0; k < 4; ++k) lo[k] = b.add({cx[k] * x, cy[k] * y, 0});
  for (int k = 0; k < 4; ++k) hi[k] = b.add({cx[k] * x, cy[k] * y, p.height_m});
  for (int k = 0; k < 4; ++k) b.quad(lo[k], hi[k], hi[(k + 1) % 4], lo[(k + 1) % 4]);  // normals inward
  return b.mesh;
}

TriMesh funnel(const FunnelParams& p) {
  require_positive(p.top_diameter_m, "funnel top_diameter_m");
  require_positive(p.outlet_diameter_m, "funnel outlet_diameter_m");
  require_positive(p.cone_height_m, "funnel cone_height_m");
  require_positive(p.outlet_length_m, "funnel outlet_length_m");
  require_segments(p.segments, "funnel segments");
  if (!(p.outlet_diameter_m < p.top_diameter_m))
    throw std::invalid_argument("funnel outlet_diameter_m must be smaller than top_diameter_m");
  const double R = p.top_diameter_m / 2, r = p.outlet_diameter_m / 2, zj = p.outlet_length_m;
  // Profile from the rim downwards: normals face the axis
  return revolve({{R, zj + p.cone_height_m}, {r, zj}, {r, 0}}, false, p.segments);
}

double ball_valve_gate_radius(const BallValveParams& p) {
  require_positive(p.bore_diameter_m, "ball_valve bore_diameter_m");
  require_positive(p.gate_thickness_m, "ball_valve gate_thickness_m");
  require_positive(p.gate_clearance_m, "ball_valve gate_clearance_m");
  require_segments(p.segments, "ball_valve segments");
  // Farthest point of the disc from its centre: sqrt(r^2 + (t/2)^2); it must stay gate_clearance_m
  // inside the bore's inradius at every gate angle
  const double reach = p.bore_diameter_m / 2 * std::cos(kPi / p.segments) - p.gate_clearance_m;
  const double h = p.gate_thickness_m / 2;
  if (!(reach > h))
    throw std::invalid_argument("ball_valve: gate_thickness_m/2 + gate_clearance_m leave no room for a gate");
  return std::sqrt(reach * reach - h * h);
}

TriMesh ball_valve_body(const BallValveParams& p) {
  require_positive(p.bore_diameter_m, "ball_valve bore_diameter_m");
  require_positive(p.wall_m, "ball_valve wall_m");
  require_positive(p.length_m, "ball_valve length_m");
  require_segments(p.segments, "ball_valve segments");
  const double r = p.bore_diameter_m / 2, R = r + p.wall_m;
  return revolve({{r, 0}, {R, 0}, {R, p.length_m}, {r, p.length_m}}, true, p.segments);
}

TriMesh ball_valve_gate(const BallValveParams& p) {
  const double r = ball_valve_gate_radius(p), h = p.gate_thickness_m / 2;
  if (!(2 * h < p.length_m)) throw std::invalid_argument("ball_valve gate_thickness_m must be below length_m");
  return revolve({{0, -h}, {r, -h}, {r, h}, {0, h}}, true, p.segments);
}

TriMesh hatch(const HatchParams& p) {
  require_positive(p.side_m, "hatch side_m");
  if (p.divisions < 1) throw std::invalid_argument("hatch divisions must be at least 1");
  const int n = p.divisions;
  Builder b;
  std::vector<int> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      v.push_back(b.add({p.side_m * (double(i) / n - 0.5), p.side_m * (double(j) / n - 0.5), 0}));
  auto at = [&](int i, int j) { return v[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) b.quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));  // +z
  return b.mesh;
}

TriMesh flat_plate(const FlatPlateParams& p) {
  require_positive(p.length_x_m, "flat_plate length_x_m");
  require_positive(p.width_y_m, "flat_plate width_y_m");
  require_positive(p.thickness_m, "flat_plate thickness_m");
  return box({-p.length_x_m / 2, -p.width_y_m / 2, -p.thickness_m}, {p.length_x_m / 2, p.width_y_m / 2, 0});
}

namespace {
void check_shear_cell(const ShearCellParams& p) {
  require_positive(p.inner_radius_m, "shear cell inner_radius_m");
  require_positive(p.outer_radius_m, "shear cell outer_radius_m");
  require_positive(p.depth_m, "shear cell depth_m");
  require_positive(p.wall_m, "shear cell wall_m");
  require_positive(p.base_m, "shear cell base_m");
  require_segments(p.segments, "shear cell segments");
  if (!(p.inner_radius_m < p.outer_radius_m))
    throw std::invalid_argument("shear cell inner_radius_m must be below outer_radius_m");
  if (!(p.wall_m < p.inner_radius_m)) throw std::invalid_argument("shear cell wall_m must be below inner_radius_m");
}
}  // namespace

TriMesh annular_shear_cell_base(const ShearCellParams& p) {
  check_shear_cell(p);
  const double a = p.inner_radius_m, b = p.outer_radius_m, w = p.wall_m, d = p.depth_m;
  // U-shaped cross-section, counter-clockwise: underside, outer wall, down into the channel, floor,
  // up the inner wall, back down the inside of the ring
  return revolve({{a - w, -p.base_m}, {b + w, -p.base_m}, {b + w, d}, {b, d}, {b, 0}, {a, 0}, {a, d}, {a - w, d}},
                 true, p.segments);
}

TriMesh shear_cell_wall_plate(const ShearCellParams& p) {
  check_shear_cell(p);
  const double a = p.inner_radius_m - p.wall_m / 2, b = p.outer_radius_m + p.wall_m / 2;
  return revolve({{a, -p.base_m}, {b, -p.base_m}, {b, 0}, {a, 0}}, true, p.segments);
}

double shear_cell_vane_angle(const ShearCellParams& p) {
  check_shear_cell(p);
  require_positive(p.vane_thickness_m, "shear cell vane_thickness_m");
  return p.vane_thickness_m / (0.5 * (p.inner_radius_m + p.outer_radius_m));
}

TriMesh annular_shear_cell_lid(const ShearCellParams& p) {
  check_shear_cell(p);
  require_positive(p.lid_clearance_m, "shear cell lid_clearance_m");
  require_positive(p.lid_thickness_m, "shear cell lid_thickness_m");
  require_positive(p.vane_height_m, "shear cell vane_height_m");
  if (p.vanes < 1) throw std::invalid_argument("shear cell vanes must be at least 1");
  const double a = p.inner_radius_m + p.lid_clearance_m, b = p.outer_radius_m - p.lid_clearance_m;
  if (!(a < b)) throw std::invalid_argument("shear cell lid_clearance_m leaves no lid");
  const double t = p.lid_thickness_m, h = p.vane_height_m;

  // Angular grid: each period 2 pi / vanes holds one vane (delta wide, centred on 2 pi k/vanes) and a
  // gap, each split into steps no wider than 2 pi / segments
  const double period = 2 * kPi / p.vanes, delta = shear_cell_vane_angle(p);
  if (!(delta < period)) throw std::invalid_argument("shear cell vanes are too thick or too many to fit");
  const double step = 2 * kPi / p.segments;
  const int vane_steps = std::max(1, int(std::ceil(delta / step - 1e-9)));
  const int gap_steps = std::max(1, int(std::ceil((period - delta) / step - 1e-9)));
  std::vector<double> ray;   // angle of each ray
  std::vector<bool> vane;    // sector from ray k to ray k+1 is a vane
  for (int k = 0; k < p.vanes; ++k) {
    const double start = k * period - delta / 2;
    for (int g = 0; g < vane_steps; ++g) {
      ray.push_back(start + g * delta / vane_steps);
      vane.push_back(true);
    }
    for (int g = 0; g < gap_steps; ++g) {
      ray.push_back(start + delta + g * (period - delta) / gap_steps);
      vane.push_back(false);
    }
  }
  const int m = int(ray.size());

  // Clearance to the polygonal channel walls (base polygon: vertices at the wall radii, `segments`
  // sides), at any relative rotation: the lid's outer vertices inside the outer wall's inradius, the
  // inradius of the lid's inner face outside the inner wall's vertices
  double widest = 0;
  for (int k = 0; k < m; ++k) widest = std::max(widest, (k + 1 < m ? ray[k + 1] : ray[0] + 2 * kPi) - ray[k]);
  if (!(b < p.outer_radius_m * std::cos(kPi / p.segments)) || !(a * std::cos(widest / 2) > p.inner_radius_m))
    throw std::invalid_argument("shear cell lid_clearance_m is too small for the polygonal walls at " +
                                std::to_string(p.segments) + " segments");

  // Vertices per ray: (r, z) -> index; the vane-level points only where a vane sector touches the ray
  Builder bld;
  std::vector<std::map<std::pair<int, int>, int>> vid(m);  // (radius 0:a 1:b, level 0:-h 1:0 2:t)
  const double radius[2] = {a, b}, level[3] = {-h, 0, t};
  auto V = [&](int k, int ri, int li) {
    k %= m;
    auto key = std::make_pair(ri, li);
    auto it = vid[k].find(key);
    if (it != vid[k].end()) return it->second;
    const double r = radius[ri];
    const int id = bld.add({r * std::cos(ray[k]), r * std::sin(ray[k]), level[li]});
    vid[k].emplace(key, id);
    return id;
  };
  // One profile step (r0,z0) -> (r1,z1) swept from ray k to ray k+1 (see revolve for the orientation)
  auto sweep = [&](int k, int r0, int l0, int r1, int l1) {
    bld.quad(V(k, r0, l0), V(k + 1, r0, l0), V(k + 1, r1, l1), V(k, r1, l1));
  };
  for (int k = 0; k < m; ++k) {
    // counter-clockwise cross-sections: plate (a,0) (b,0) (b,t) (a,t); vane (a,-h) (b,-h) (b,0) (b,t)
    // (a,t) (a,0)
    if (vane[k]) {
      sweep(k, 0, 0, 1, 0);
      sweep(k, 1, 0, 1, 1);
    } else {
      sweep(k, 0, 1, 1, 1);
    }
    sweep(k, 1, 1, 1, 2);
    sweep(k, 1, 2, 0, 2);
    sweep(k, 0, 2, 0, 1);
    if (vane[k]) sweep(k, 0, 1, 0, 0);
  }
  // Vane side faces in the ray planes, facing the gap next to them
  for (int k = 0; k < m; ++k) {
    const int prev = (k + m - 1) % m;
    if (vane[k] == vane[prev]) continue;
    // (a,-h) (b,-h) (b,0) (a,0) in the ray plane is counter-clockwise seen from -e_theta
    if (vane[k])
      bld.quad(V(k, 0, 0), V(k, 1, 0), V(k, 1, 1), V(k, 0, 1));
    else
      bld.quad(V(k, 0, 0), V(k, 0, 1), V(k, 1, 1), V(k, 1, 0));
  }
  return bld.mesh;
}

std::vector<GeneratedAsset> standard_assets(int segments) {
  if (segments != 0) require_segments(segments, "standard_assets segments");
  auto seg = [segments](int def) { return segments > 0 ? segments : def; };
  std::vector<GeneratedAsset> out;
  auto add = [&out](const std::string& file, TriMesh mesh, bool shell, const std::string& what) {
    mesh.source = file;
    out.push_back({file, std::move(mesh), shell, what});
  };

  add("box_cavity.stl", box_cavity(), false, "press die: 0.60 x 0.30 m tile pocket, 0.04 m deep, in a solid block");
  CylinderDieParams die;
  die.segments = seg(die.segments);
  add("cylinder_die.stl", cylinder_die(die), false, "compression die: solid cup, bore 50 mm diameter, 30 mm deep");
  add("punch.stl", punch(die), false, "punch for the compression die: 49.8 mm diameter, 40 mm long");
  add("feed_shoe.stl", feed_shoe(), true, "feed shoe: four walls 0.64 x 0.34 m, 0.10 m high, open top and bottom");
  // The small die of cases/press/small_fill.yaml and its shoe: the table reaches 45 mm beyond the pocket
  // on every side, so the shoe (36 mm long inside) can wait on it beside the pocket
  BoxCavityParams small_die;
  small_die.length_x_m = 0.030, small_die.width_y_m = 0.020, small_die.depth_m = 0.008;
  small_die.wall_m = 0.045, small_die.base_m = 0.005;
  add("small_die.stl", box_cavity(small_die), false, "small press die: 30 x 20 mm pocket, 8 mm deep, in a 120 x 110 mm block");
  add("multi_cavity_die.stl", multi_cavity_die(), false,
      "press die with 2 x 2 pockets of 13.5 x 8.5 mm, 8 mm deep, 3 mm webs, in a 120 x 110 mm block");
  // The die of cases/press/tile_fill.yaml: the 30 x 60 cm tile pocket (x 0.60 m, y 0.30 m), 20 mm deep (the
  // fill depth of a 10 mm green tile, about twice its thickness), in a block whose table reaches 0.37 m
  // beyond the pocket on the -y side, where feed_shoe.stl waits with its charge, 60 mm on the +y side,
  // where the shoe's front wall goes at the end of its stroke, and 40 mm in x
  MultiCavityDieParams tile_die;
  tile_die.pockets = {{-0.30, 0.30, -0.15, 0.15, 0.020}};
  tile_die.x_lo_m = -0.34, tile_die.x_hi_m = 0.34, tile_die.y_lo_m = -0.52, tile_die.y_hi_m = 0.21;
  tile_die.base_m = 0.005;
  add("tile_die.stl", multi_cavity_die(tile_die), false,
      "tile press die: 0.60 x 0.30 m pocket, 20 mm deep, in a 0.68 x 0.73 m block, its table 0.37 m long on the -y side");
  FeedShoeParams small_shoe;
  small_shoe.length_x_m = 0.036, small_shoe.width_y_m = 0.026, small_shoe.height_m = 0.025;
  add("small_feed_shoe.stl", feed_shoe(small_shoe), true, "small feed shoe: four walls 36 x 26 mm, 25 mm high");
  FunnelParams fun;
  fun.segments = seg(fun.segments);
  add("funnel.stl", funnel(fun), true, "funnel: cone 120 -> 20 mm diameter, 100 mm high, 25 mm outlet tube");
  BallValveParams valve;
  valve.segments = seg(valve.segments);
  add("ball_valve_body.stl", ball_valve_body(valve), false, "valve body: tube, bore 20 mm, wall 3 mm, 30 mm long");
  add("ball_valve_gate.stl", ball_valve_gate(valve), false, "valve gate: disc 1.5 mm thick, turns about x to open");
  add("hatch.stl", hatch(), true, "hatch: 40 x 40 mm plate closing the funnel outlet");
  add("flat_plate.stl", flat_plate(), false, "test plate: 100 x 100 x 5 mm");
  ShearCellParams cell;
  cell.segments = seg(cell.segments);
  add("shear_cell_base.stl", annular_shear_cell_base(cell), false,
      "ring shear cell base: annular trough, channel 30-50 mm radius, 25 mm deep");
  add("shear_cell_lid.stl", annular_shear_cell_lid(cell), false,
      "ring shear cell lid: annular plate with 16 radial vanes underneath (flipped: the floor vanes)");
  add("shear_cell_wall_plate.stl", shear_cell_wall_plate(cell), false,
      "wall friction plate: flat annulus 27.5-52.5 mm radius, 5 mm thick, set on the shear cell's floor");
  return out;
}

}  // namespace tiledem
