// Mesh checking and repair with CGAL Polygon_mesh_processing. The only file of tiledem that includes
// CGAL (compiled in its own target, tiledem_meshcheck, because CGAL adds -frounding-math).
//
// Pipeline: polygon soup (our TriMesh) -> weld -> drop collapsed/duplicate/zero-area triangles ->
// refuse non-manifold edges -> CGAL soup orientation -> Surface_mesh -> stitch -> closedness ->
// self-intersections -> outward orientation -> measures -> back to TriMesh.
#include "mesh_check.h"

#include <CGAL/Cartesian_converter.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <utility>
#include <vector>

namespace tiledem {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using SM = CGAL::Surface_mesh<P3>;
using Tri = std::array<std::size_t, 3>;
namespace PMP = CGAL::Polygon_mesh_processing;

std::string fmt_point(const Vec3& p) {
  std::ostringstream s;
  s.precision(4);
  s << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return s.str();
}
std::string near(const Vec3& p) { return "first near " + fmt_point(p) + " m"; }
std::string fmt_num(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}
Vec3 to_vec(const P3& p) { return {p.x(), p.y(), p.z()}; }
P3 to_p3(const Vec3& v) { return {v.x, v.y, v.z}; }

std::uint64_t edge_key(std::size_t a, std::size_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(a) << 32) | std::uint64_t(b);
}

// Messages and the repair/refuse decision for one check.
struct Checker {
  std::string name;
  const MeshCheckOptions& opt;
  MeshReport& rep;

  [[noreturn]] void refuse(const std::string& what) const { throw MeshError(name + ": " + what); }
  // A defect that can be repaired: record the action, or refuse in check-only mode.
  void repair_or_refuse(const std::string& defect, const std::string& action) {
    if (!opt.repair) refuse(defect + " (check only: repair is off)");
    rep.repairs.push_back(action);
  }
};

// Union-find over a small index range.
struct UnionFind {
  std::vector<std::size_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
};

// Weld vertices closer than `tol` (m): the first vertex of each cluster represents it. Returns the new
// index of every input vertex; `points` receives the representatives in order of first appearance.
std::vector<std::size_t> weld(const std::vector<Vec3>& in, double tol, std::vector<Vec3>& points) {
  std::vector<std::size_t> map(in.size());
  double max_abs = 0;
  for (const Vec3& p : in) max_abs = std::max({max_abs, std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
  // Exact weld when the tolerance is zero or too small for integer grid cells (below float spacing)
  if (tol <= 0 || !(max_abs / tol < 1e15)) {
    std::map<std::array<double, 3>, std::size_t> index_of;
    for (std::size_t i = 0; i < in.size(); ++i) {
      auto r = index_of.emplace(std::array<double, 3>{in[i].x + 0.0, in[i].y + 0.0, in[i].z + 0.0}, points.size());
      if (r.second) points.push_back(in[i]);
      map[i] = r.first->second;
    }
    return map;
  }
  // Hash grid of cell size tol: a neighbour within tol lies in one of the 27 cells around
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
      // Unsigned arithmetic: the products wrap by definition (signed overflow would be UB)
      return std::size_t(std::uint64_t(c[0]) * 73856093u ^ std::uint64_t(c[1]) * 19349663u ^
                         std::uint64_t(c[2]) * 83492791u);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::size_t>, CellHash> grid;
  const double tol2 = tol * tol;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Vec3& p = in[i];
    const std::array<std::int64_t, 3> c{std::int64_t(std::floor(p.x / tol)), std::int64_t(std::floor(p.y / tol)),
                                        std::int64_t(std::floor(p.z / tol))};
    std::size_t found = SIZE_MAX;
    for (int dx = -1; dx <= 1 && found == SIZE_MAX; ++dx)
      for (int dy = -1; dy <= 1 && found == SIZE_MAX; ++dy)
        for (int dz = -1; dz <= 1 && found == SIZE_MAX; ++dz) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (std::size_t r : it->second)
            if (norm2(points[r] - p) <= tol2) {
              found = r;
              break;
            }
        }
    if (found == SIZE_MAX) {
      found = points.size();
      points.push_back(p);
      grid[c].push_back(found);
    }
    map[i] = found;
  }
  return map;
}

// Undirected edge -> number of triangles using it.
std::unordered_map<std::uint64_t, int> edge_counts(const std::vector<Tri>& tris) {
  std::unordered_map<std::uint64_t, int> count;
  count.reserve(tris.size() * 2);
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) ++count[edge_key(t[k], t[(k + 1) % 3])];
  return count;
}

// Same corners in the same cyclic order?
bool same_cycle(const Tri& a, const Tri& b) {
  for (int r = 0; r < 3; ++r)
    if (a[0] == b[r] && a[1] == b[(r + 1) % 3] && a[2] == b[(r + 2) % 3]) return true;
  return false;
}

Vec3 centroid(const std::vector<Vec3>& pts, const Tri& t) { return (pts[t[0]] + pts[t[1]] + pts[t[2]]) / 3.0; }

// Vertices whose incident triangles do not form one edge-connected fan (surfaces meeting at a point).
// Returns the count and the first such vertex.
std::pair<std::size_t, std::size_t> non_manifold_vertices(const std::vector<Tri>& tris, std::size_t nv) {
  std::vector<std::vector<std::size_t>> around(nv);
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (std::size_t v : tris[t]) around[v].push_back(t);
  std::size_t count = 0, first = SIZE_MAX;
  for (std::size_t v = 0; v < nv; ++v) {
    const auto& fan = around[v];
    if (fan.size() < 2) continue;
    UnionFind uf(fan.size());
    // other end w of an edge (v, w) -> first local triangle with it (fans are small: linear search)
    std::vector<std::pair<std::size_t, std::size_t>> seen;
    for (std::size_t i = 0; i < fan.size(); ++i)
      for (std::size_t w : tris[fan[i]]) {
        if (w == v) continue;
        auto it = std::find_if(seen.begin(), seen.end(), [w](const auto& e) { return e.first == w; });
        if (it == seen.end())
          seen.emplace_back(w, i);
        else
          uf.unite(i, it->second);
      }
    std::size_t groups = 0;
    for (std::size_t i = 0; i < fan.size(); ++i) groups += uf.find(i) == i;
    if (groups > 1) {
      ++count;
      if (first == SIZE_MAX) first = v;
    }
  }
  return {count, first};
}

// Orientation visitor: CGAL copies it, so it counts through pointers.
struct OrientCounter : public PMP::Default_orientation_visitor {
  std::size_t* reversed;
  explicit OrientCounter(std::size_t* r) : reversed(r) {}
  void polygon_orientation_reversed(std::size_t) { ++*reversed; }
};

std::size_t count_border_edges(const SM& sm, Vec3* first) {
  std::size_t n = 0;
  for (auto h : sm.halfedges())
    if (sm.is_border(h)) {
      if (n == 0 && first) *first = (to_vec(sm.point(sm.source(h))) + to_vec(sm.point(sm.target(h)))) / 2.0;
      ++n;
    }
  return n;
}

// Where two triangles intersect, for the message: a point of their intersection, constructed with the
// exact kernel (with the inexact-construction kernel, CGAL::intersection of nearly coplanar triangles
// can form a non-finite point and then raise SIGFPE in GMP while converting it to an exact number;
// found by tests/fuzz/fuzz_mesh.cpp on a small binary STL). Runs once, for the first pair only.
Vec3 intersection_location(const SM& sm, SM::Face_index f, SM::Face_index g) {
  using EK = CGAL::Exact_predicates_exact_constructions_kernel;
  const CGAL::Cartesian_converter<K, EK> to_exact;
  auto tri = [&](SM::Face_index face) {
    auto h = sm.halfedge(face);
    return EK::Triangle_3(to_exact(sm.point(sm.source(h))), to_exact(sm.point(sm.target(h))),
                          to_exact(sm.point(sm.target(sm.next(h)))));
  };
  auto vec = [](const EK::Point_3& p) {
    return Vec3{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
  };
  const EK::Triangle_3 a = tri(f), b = tri(g);
  const Vec3 fallback = (vec(a[0]) + vec(a[1]) + vec(a[2])) / 3.0;
  const auto res = CGAL::intersection(a, b);
  if (!res) return fallback;
  if (const EK::Point_3* p = boost::get<EK::Point_3>(&*res)) return vec(*p);
  if (const EK::Segment_3* s = boost::get<EK::Segment_3>(&*res)) return (vec(s->source()) + vec(s->target())) / 2.0;
  if (const EK::Triangle_3* t = boost::get<EK::Triangle_3>(&*res)) return (vec((*t)[0]) + vec((*t)[1]) + vec((*t)[2])) / 3.0;
  if (const auto* v = boost::get<std::vector<EK::Point_3>>(&*res)) {
    if (v->empty()) return fallback;
    Vec3 c;
    for (const EK::Point_3& p : *v) c += vec(p);
    return c / double(v->size());
  }
  return fallback;
}

// Corners of a face in halfedge order.
Tri face_corners(const SM& sm, SM::Face_index f) {
  auto h = sm.halfedge(f);
  return {std::size_t(sm.source(h)), std::size_t(sm.target(h)), std::size_t(sm.target(sm.next(h)))};
}

}  // namespace

MeshReport check_and_repair(TriMesh& mesh, const MeshCheckOptions& opt) {
  MeshReport rep;
  rep.source = mesh.source;
  rep.shell_allowed = opt.shell;
  rep.input_vertices = mesh.vertices.size();
  rep.input_triangles = mesh.triangles.size();
  Checker ck{mesh.source.empty() ? std::string("mesh") : mesh.source, opt, rep};

  // Input validity: triangles, indices, finite coordinates, options
  if (mesh.triangles.empty()) ck.refuse("empty mesh: no triangles");
  if (!(opt.weld_tolerance_rel >= 0) || !std::isfinite(opt.weld_tolerance_rel))
    ck.refuse("invalid weld tolerance " + fmt_num(opt.weld_tolerance_rel) + " (must be finite and >= 0)");
  const std::size_t nv_in = mesh.vertices.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i : mesh.triangles[t])
      if (i < 0 || std::size_t(i) >= nv_in)
        ck.refuse("triangle " + std::to_string(t) + " refers to vertex " + std::to_string(i) + " but the mesh has " +
                  std::to_string(nv_in) + " vertices");
  for (std::size_t v = 0; v < nv_in; ++v) {
    const Vec3& p = mesh.vertices[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      ck.refuse("non-finite coordinates: vertex " + std::to_string(v) + " is " + fmt_point(p));
  }

  // Bounding box of the vertices used, and the weld tolerance relative to its diagonal
  Vec3 lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const auto& t : mesh.triangles)
    for (int i : t)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], mesh.vertices[i][k]);
        hi[k] = std::max(hi[k], mesh.vertices[i][k]);
      }
  const double diag = norm(hi - lo);
  if (diag == 0) ck.refuse("all " + std::to_string(mesh.triangles.size()) + " triangles collapse to one point " + fmt_point(lo));
  rep.weld_tolerance_m = opt.weld_tolerance_rel * diag;

  // Weld duplicate vertices
  std::vector<Vec3> pts;
  const std::vector<std::size_t> new_index = weld(mesh.vertices, rep.weld_tolerance_m, pts);
  std::vector<Tri> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) tris.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  rep.duplicate_vertices = nv_in - pts.size();
  if (rep.duplicate_vertices > 0) {
    // the first input vertex that was welded into an earlier one
    std::size_t first = 0;
    std::vector<bool> taken(pts.size(), false);
    for (std::size_t i = 0; i < nv_in; ++i) {
      if (taken[new_index[i]]) {
        first = i;
        break;
      }
      taken[new_index[i]] = true;
    }
    const std::string n = std::to_string(rep.duplicate_vertices);
    const std::string tol = fmt_num(rep.weld_tolerance_m) + " m";
    ck.repair_or_refuse(n + " duplicate vertices (within " + tol + "); " + near(mesh.vertices[first]),
                        "welded " + n + " duplicate vertices (tolerance " + tol + ")");
  }

  // Triangles that collapsed (two equal corners) and exact duplicate triangles
  {
    std::vector<Tri> kept;
    kept.reserve(tris.size());
    std::size_t collapsed = 0, duplicates = 0, opposite = 0;
    Vec3 first_collapsed, first_opposite;
    std::map<Tri, Tri> seen;  // sorted corners -> first triangle with them
    for (const Tri& t : tris) {
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
        if (collapsed++ == 0) first_collapsed = centroid(pts, t);
        continue;
      }
      Tri key = t;
      std::sort(key.begin(), key.end());
      auto r = seen.emplace(key, t);
      if (!r.second) {
        if (same_cycle(t, r.first->second)) {
          ++duplicates;
          continue;
        }
        if (opposite++ == 0) first_opposite = centroid(pts, t);
      }
      kept.push_back(t);
    }
    if (opposite > 0)
      ck.refuse(std::to_string(opposite) +
                " pairs of coincident triangles with opposite orientation (a double-sided or internal face); " +
                near(first_opposite));
    if (collapsed > 0) {
      rep.degenerate_triangles += collapsed;
      const std::string n = std::to_string(collapsed);
      ck.repair_or_refuse(n + " degenerate triangles (two corners coincide); " + near(first_collapsed),
                          "removed " + n + " degenerate triangles (two corners coincide)");
    }
    if (duplicates > 0) {
      rep.duplicate_triangles = duplicates;
      const std::string n = std::to_string(duplicates);
      ck.repair_or_refuse(n + " duplicate triangles", "removed " + n + " duplicate triangles");
    }
    tris.swap(kept);
  }

  // Zero-area triangles with three distinct collinear corners (exact predicate). Removed here when each
  // of their edges is used once (a dangling sliver) or more than twice (a sliver doubling an edge);
  // slivers inside a closed surface are left to CGAL's edge collapses on the mesh below.
  std::size_t slivers_left = 0;
  {
    auto count = edge_counts(tris);
    std::vector<Tri> kept;
    kept.reserve(tris.size());
    std::size_t removed = 0;
    Vec3 first;
    for (const Tri& t : tris) {
      if (!CGAL::collinear(to_p3(pts[t[0]]), to_p3(pts[t[1]]), to_p3(pts[t[2]]))) {
        kept.push_back(t);
        continue;
      }
      bool removable = true;
      for (int k = 0; k < 3; ++k) removable = removable && count[edge_key(t[k], t[(k + 1) % 3])] != 2;
      if (!removable) {
        ++slivers_left;
        kept.push_back(t);
        continue;
      }
      for (int k = 0; k < 3; ++k) --count[edge_key(t[k], t[(k + 1) % 3])];
      if (removed++ == 0) first = centroid(pts, t);
    }
    if (removed > 0) {
      rep.degenerate_triangles += removed;
      const std::string n = std::to_string(removed);
      ck.repair_or_refuse(n + " zero-area triangles (collinear corners); " + near(first),
                          "removed " + n + " zero-area triangles (collinear corners)");
    }
    tris.swap(kept);
  }
  if (tris.empty()) ck.refuse("no triangles left after removing " + std::to_string(rep.degenerate_triangles) + " degenerate ones");

  // Vertices no triangle uses (the others keep their order)
  {
    std::vector<std::size_t> remap(pts.size(), SIZE_MAX);
    for (const Tri& t : tris)
      for (std::size_t v : t) remap[v] = 0;
    std::vector<Vec3> used;
    used.reserve(pts.size());
    for (std::size_t v = 0; v < pts.size(); ++v)
      if (remap[v] == 0) {
        remap[v] = used.size();
        used.push_back(pts[v]);
      }
    for (Tri& t : tris)
      for (std::size_t& v : t) v = remap[v];
    rep.unreferenced_vertices = pts.size() - used.size();
    if (rep.unreferenced_vertices > 0) {
      const std::string n = std::to_string(rep.unreferenced_vertices);
      ck.repair_or_refuse(n + " unreferenced vertices", "removed " + n + " unreferenced vertices");
    }
    pts.swap(used);
  }

  // Non-manifold edges: refused (which two of the triangles belong together is a guess)
  std::size_t border_soup = 0;
  {
    const auto count = edge_counts(tris);
    std::size_t nm = 0;
    for (const auto& e : count) {
      nm += e.second > 2;
      border_soup += e.second == 1;
    }
    if (nm > 0) {
      Vec3 first;
      bool found = false;
      for (std::size_t t = 0; t < tris.size() && !found; ++t)
        for (int k = 0; k < 3 && !found; ++k)
          if (count.at(edge_key(tris[t][k], tris[t][(k + 1) % 3])) > 2) {
            first = (pts[tris[t][k]] + pts[tris[t][(k + 1) % 3]]) / 2.0;
            found = true;
          }
      ck.refuse(std::to_string(nm) + " non-manifold edges (shared by more than two triangles); " + near(first));
    }
  }

  // Non-manifold vertices (surfaces touching at a point): refused. The soup orientation would split
  // them, but the two copies then touch, which CGAL (rightly) counts as a self-intersection.
  {
    const auto nmv = non_manifold_vertices(tris, pts.size());
    if (nmv.first > 0)
      ck.refuse(std::to_string(nmv.first) + " non-manifold vertices (surfaces meeting at a single point); " +
                near(pts[nmv.second]));
  }

  // Consistent orientation (CGAL polygon-soup orientation)
  std::vector<P3> points;
  points.reserve(pts.size());
  for (const Vec3& p : pts) points.push_back(to_p3(p));
  std::vector<Tri> oriented = tris;
  std::size_t reversed = 0;
  PMP::orient_polygon_soup(points, oriented, CGAL::parameters::visitor(OrientCounter(&reversed)));
  {
    std::size_t border_after = 0;
    const auto count = edge_counts(oriented);
    for (const auto& e : count) border_after += e.second == 1;
    if (border_after > border_soup) {
      // the orientation had to cut the surface open (new points on the cut): no consistent
      // orientation exists
      Vec3 first;
      bool found = false;
      for (std::size_t t = 0; t < oriented.size() && !found; ++t)
        for (int k = 0; k < 3 && !found; ++k) {
          const std::size_t a = oriented[t][k], b = oriented[t][(k + 1) % 3];
          if (count.at(edge_key(a, b)) == 1 && (a >= pts.size() || b >= pts.size())) {
            first = (to_vec(points[a]) + to_vec(points[b])) / 2.0;
            found = true;
          }
        }
      ck.refuse("the surface cannot be oriented consistently (non-orientable, like a Moebius band): " +
                std::to_string((border_after - border_soup) / 2) +
                " edges join triangles of incompatible orientation; " + near(first));
    }
  }
  if (reversed > 0) {
    rep.reoriented_triangles = reversed;
    const std::string n = std::to_string(reversed);
    ck.repair_or_refuse(n + " triangles are oriented inconsistently with their neighbours",
                        "reversed " + n + " triangles to make the orientation consistent");
  }

  // Surface mesh
  if (!PMP::is_polygon_soup_a_polygon_mesh(oriented))
    ck.refuse("the triangles do not form a valid surface after orientation (" + std::to_string(oriented.size()) +
              " triangles); please report this mesh");
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(points, oriented, sm);

  // Stitch border edges that coincide geometrically (a safety net: welding has merged their vertices)
  if (!CGAL::is_closed(sm)) {
    const std::size_t stitched = PMP::stitch_borders(sm);
    if (stitched > 0) {
      sm.collect_garbage();
      rep.stitched_edges = stitched;
      const std::string n = std::to_string(stitched);
      ck.repair_or_refuse(n + " pairs of coincident border edges", "stitched " + n + " pairs of coincident border edges");
    }
  }

  // Zero-area triangles inside the surface: CGAL's edge collapses and flips
  if (slivers_left > 0) {
    Vec3 first;
    std::size_t found = 0;
    for (auto f : sm.faces())
      if (PMP::is_degenerate_triangle_face(f, sm)) {
        if (found++ == 0) {
          const Tri c = face_corners(sm, f);
          first = (to_vec(sm.point(SM::Vertex_index(c[0]))) + to_vec(sm.point(SM::Vertex_index(c[1]))) +
                   to_vec(sm.point(SM::Vertex_index(c[2])))) / 3.0;
        }
      }
    if (found > 0) {
      const std::string n = std::to_string(found);
      const std::string defect = n + " zero-area triangles (collinear corners); " + near(first);
      if (!opt.repair) ck.refuse(defect + " (check only: repair is off)");
      const std::size_t border_before = count_border_edges(sm, nullptr);
      const std::size_t faces_before = sm.number_of_faces();
      const bool ok = PMP::remove_degenerate_faces(sm);
      sm.collect_garbage();
      std::size_t still = 0;
      for (auto f : sm.faces()) still += PMP::is_degenerate_triangle_face(f, sm);
      if (!ok || still > 0 || count_border_edges(sm, nullptr) > border_before)
        ck.refuse(defect + ", and CGAL's edge collapses cannot remove them without opening the surface");
      rep.degenerate_triangles += found;
      rep.repairs.push_back("replaced " + n + " zero-area triangles (collinear corners) by edge flips/collapses (" +
                            std::to_string(faces_before) + " -> " + std::to_string(sm.number_of_faces()) +
                            " triangles)");
    }
  }

  // Closed?
  {
    Vec3 first;
    rep.border_edges = count_border_edges(sm, &first);
    rep.closed = rep.border_edges == 0;
    if (!rep.closed && !opt.shell)
      ck.refuse(std::to_string(rep.border_edges) + " border edges, the mesh is not closed; " + near(first) +
                " (an open surface needs shell: true)");
  }

  // Self-intersections (refused for closed meshes and shells alike)
  {
    std::vector<std::pair<SM::Face_index, SM::Face_index>> pairs;
    PMP::self_intersections(sm, std::back_inserter(pairs));
    if (!pairs.empty())
      ck.refuse(std::to_string(pairs.size()) + " pairs of self-intersecting triangles; " +
                near(intersection_location(sm, pairs.front().first, pairs.front().second)));
  }

  // Connected components
  auto fcc = sm.add_property_map<SM::Face_index, std::size_t>("f:tiledem_cc", 0).first;
  rep.components = PMP::connected_components(sm, fcc);

  // Outward orientation of closed meshes: each closed component must bound a volume (nested
  // components, e.g. a hollow, face the other way: CGAL decides by nesting)
  if (rep.closed) {
    SM outward = sm;
    PMP::orient_to_bound_a_volume(outward);
    std::size_t flipped = 0;
    std::vector<bool> component_flipped(rep.components, false);
    for (auto f : sm.faces())
      if (!same_cycle(face_corners(sm, f), face_corners(outward, f))) {
        ++flipped;
        component_flipped[fcc[f]] = true;
      }
    if (flipped > 0) {
      rep.inside_out_triangles = flipped;
      const std::string n = std::to_string(flipped);
      if (flipped == sm.number_of_faces()) {
        rep.was_inside_out = true;
        ck.repair_or_refuse("is inside-out (all " + n + " triangles face inward)",
                            "was inside-out: reversed all " + n + " triangles to face outward");
      } else {
        const std::size_t nc = std::count(component_flipped.begin(), component_flipped.end(), true);
        ck.repair_or_refuse(std::to_string(nc) + " of " + std::to_string(rep.components) +
                                " closed components are inside-out (" + n + " triangles face inward)",
                            "reversed " + n + " triangles so that " + std::to_string(nc) + " inside-out components of " +
                                std::to_string(rep.components) + " face outward");
      }
      sm = outward;
    }
  }

  // Measures
  rep.area_m2 = PMP::area(sm);
  // Volume by the divergence theorem about the bounding-box centre (PMP::volume sums tetrahedra from
  // the origin, which loses digits for a small mesh placed far from it)
  if (rep.closed) {
    const Vec3 c0 = 0.5 * (lo + hi);
    double six_v = 0;
    for (auto f : sm.faces()) {
      const Tri c = face_corners(sm, f);
      const Vec3 a = to_vec(sm.point(SM::Vertex_index(c[0]))) - c0, b = to_vec(sm.point(SM::Vertex_index(c[1]))) - c0,
                 d = to_vec(sm.point(SM::Vertex_index(c[2]))) - c0;
      six_v += dot(a, cross(b, d));
    }
    rep.volume_m3 = six_v / 6;
  }
  rep.vertices = sm.number_of_vertices();
  rep.triangles = sm.number_of_faces();
  rep.bbox_min_m = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
  rep.bbox_max_m = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (auto v : sm.vertices())
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = to_vec(sm.point(v));
      rep.bbox_min_m[k] = std::min(rep.bbox_min_m[k], p[k]);
      rep.bbox_max_m[k] = std::max(rep.bbox_max_m[k], p[k]);
    }

  // Warnings
  const double extent = norm(rep.bbox_max_m - rep.bbox_min_m);
  if (extent > 20)
    rep.warnings.push_back("bounding-box diagonal is " + fmt_num(extent) +
                           " m: is the file in millimetres? (placement scale 0.001)");
  if (extent < 1e-3)
    rep.warnings.push_back("bounding-box diagonal is " + fmt_num(extent) + " m: is the unit right?");
  if (rep.components > 1)
    rep.warnings.push_back(std::to_string(rep.components) + " connected components");

  // Write the repaired mesh back (only when something changed: the input order is kept otherwise)
  if (opt.repair && !rep.repairs.empty()) {
    mesh.vertices.clear();
    mesh.triangles.clear();
    mesh.vertices.reserve(sm.number_of_vertices());
    for (auto v : sm.vertices()) mesh.vertices.push_back(to_vec(sm.point(v)));
    mesh.triangles.reserve(sm.number_of_faces());
    for (auto f : sm.faces()) {
      const Tri c = face_corners(sm, f);
      mesh.triangles.push_back({int(c[0]), int(c[1]), int(c[2])});
    }
  }
  return rep;
}

std::string MeshReport::to_text() const {
  std::ostringstream s;
  s.precision(6);
  s << (source.empty() ? std::string("mesh") : source) << ": " << (closed ? "closed" : "open surface (shell)") << ", "
    << vertices << " vertices, " << triangles << " triangles, " << components << " component"
    << (components == 1 ? "" : "s") << "\n";
  if (input_vertices != vertices || input_triangles != triangles)
    s << "  as given: " << input_vertices << " vertices, " << input_triangles << " triangles\n";
  s << "  bounding box: [" << bbox_min_m.x << ", " << bbox_max_m.x << "] x [" << bbox_min_m.y << ", " << bbox_max_m.y
    << "] x [" << bbox_min_m.z << ", " << bbox_max_m.z << "] m\n";
  s << "  size: " << bbox_max_m.x - bbox_min_m.x << " x " << bbox_max_m.y - bbox_min_m.y << " x "
    << bbox_max_m.z - bbox_min_m.z << " m\n";
  s << "  area: " << area_m2 << " m^2";
  if (closed) s << ", volume: " << volume_m3 << " m^3";
  s << "\n";
  if (!closed) s << "  border edges: " << border_edges << "\n";
  if (repairs.empty()) {
    s << "  repairs: none needed\n";
  } else {
    s << "  repairs:\n";
    for (const auto& r : repairs) s << "    - " << r << "\n";
  }
  for (const auto& w : warnings) s << "  warning: " << w << "\n";
  return s.str();
}

}  // namespace tiledem
