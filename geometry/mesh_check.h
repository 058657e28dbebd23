// Checking and repairing triangle meshes before they become walls (CGAL Polygon_mesh_processing inside
// mesh_check.cpp; no CGAL type appears here).
//
// What is repaired (safe: the surface stays the same set of points):
//   - duplicate vertices within a tolerance are welded,
//   - triangles that collapse (two equal corners after welding) or have zero area are removed,
//   - exact duplicate triangles (same corners, same orientation) are reduced to one,
//   - vertices no triangle uses are removed,
//   - inconsistent orientation is made consistent (CGAL polygon-soup orientation),
//   - border edges that coincide geometrically are stitched,
//   - closed meshes are made outward-oriented (each closed component bounds a volume).
// What is refused (MeshError naming the file, the defect, the count and the place of the first one):
//   border edges of a mesh that must be closed, non-manifold edges, non-manifold vertices (surfaces
//   touching at a point: split apart they would touch, i.e. self-intersect), coincident triangles of
//   opposite orientation, a non-orientable surface, self-intersections, non-finite coordinates, bad
//   indices, no triangles.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "mesh.h"
#include "vec3.h"

namespace tiledem {

struct MeshCheckOptions {
  // An open surface is allowed (plate, feed-shoe walls, funnel shell): border edges are fine, and the
  // orientation need only be consistent (there is no outside to point to).
  bool shell = false;
  // false: check only. Any defect that would need a repair throws MeshError instead, and the mesh is
  // left unchanged (use it to verify that a mesh needs no repair, e.g. generated assets).
  bool repair = true;
  // Vertices closer than weld_tolerance_rel * (bounding-box diagonal) are welded (dimensionless; 0 welds
  // only exactly equal positions).
  double weld_tolerance_rel = 1e-9;
};

// What check_and_repair found and did. Counts are of the mesh as given unless stated otherwise.
struct MeshReport {
  std::string source;                   // mesh.source ("" if none)
  bool shell_allowed = false;           // the options' `shell`
  std::size_t input_vertices = 0;
  std::size_t input_triangles = 0;
  std::size_t vertices = 0;             // after repair
  std::size_t triangles = 0;            // after repair
  std::size_t components = 0;           // connected components (through edges), after repair
  std::size_t border_edges = 0;         // after repair; 0 for a closed mesh
  bool closed = false;                  // no border edges
  double weld_tolerance_m = 0;          // absolute weld tolerance used, m

  // Defects found (each one repaired; the repairs list says how)
  std::size_t duplicate_vertices = 0;      // welded into another vertex
  std::size_t degenerate_triangles = 0;    // collapsed or zero-area, removed
  std::size_t duplicate_triangles = 0;     // extra copies removed
  std::size_t unreferenced_vertices = 0;   // removed
  std::size_t reoriented_triangles = 0;    // reversed to make the orientation consistent
  std::size_t stitched_edges = 0;          // pairs of border halfedges stitched
  std::size_t inside_out_triangles = 0;    // reversed to make closed components point outward
  bool was_inside_out = false;             // every triangle of the closed mesh faced inward

  double volume_m3 = 0;                 // enclosed volume (closed meshes; 0 for shells), m^3
  double area_m2 = 0;                   // surface area, m^2
  Vec3 bbox_min_m, bbox_max_m;          // axis-aligned bounding box, m, mesh frame

  std::vector<std::string> repairs;     // one line per repair done; empty: the mesh needed none
  std::vector<std::string> warnings;    // things worth a look that are not defects

  bool repaired() const { return !repairs.empty(); }
  // Human-readable multi-line summary for `tiledem mesh check FILE`.
  std::string to_text() const;
};

// Check `mesh` (m, any frame) and repair what is safe, in place (see the file comment for the list).
// With opt.repair = false nothing is changed and a needed repair throws instead. Throws MeshError for a
// refused defect; its message names mesh.source (or "mesh"), the defect, the count and where the first
// one is, e.g. "die.stl: 12 border edges, the mesh is not closed; first near (0.1, 0.3, 0.02) m".
// Coordinates in messages and the report are in the mesh's own frame. Vertex order is kept where no
// vertex is removed; triangle order is kept where none is removed.
MeshReport check_and_repair(TriMesh& mesh, const MeshCheckOptions& opt = {});

}  // namespace tiledem
