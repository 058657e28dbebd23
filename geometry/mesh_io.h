// Reading and writing triangle meshes. Reading goes through assimp (STL ASCII and binary, OBJ, PLY and
// whatever else assimp reads); writing is binary STL only (what the asset generator needs).
// No assimp type appears here.
#pragma once
#include <string>

#include "mesh.h"
#include "vec3.h"

namespace tiledem {

// Where a mesh file's body goes in the world: world = rotation * (scale * p_file) + translation_m.
// `scale` converts the file's length unit to metres (0.001 for a file drawn in millimetres).
struct MeshPlacement {
  double scale = 1;     // file unit -> m (dimensionless factor), must be finite and > 0
  Vec3 translation_m;   // m, world frame
  Quat rotation;        // file frame -> world frame; normalised before use
};

// Apply a placement to every vertex of `mesh`, in place: p -> rotation * (scale * p) + translation_m.
// Throws MeshError (naming mesh.source) if the scale is not finite and > 0, or the rotation is not a
// finite, non-zero quaternion.
void apply_placement(TriMesh& mesh, const MeshPlacement& placement);

// Load a triangle mesh file and place it in the world (see MeshPlacement); the result is in metres,
// world frame, with mesh.source = path.
//
// Every face of every mesh in the file's scene is merged into one TriMesh (node transforms applied);
// polygons are triangulated, points and lines dropped, normals/uvs/colours removed. Vertices at exactly
// the same position are welded (across meshes too), so that a unit cube in STL gives 8 vertices.
// assimp's JoinIdenticalVertices is not used: its epsilon is absolute (about 1e-5 file units) and
// applied unevenly. Nothing else is repaired here: check_and_repair (mesh_check.h) welds with a relative
// tolerance and repairs the rest.
//
// Note: assimp stores coordinates as 32-bit floats, so loaded coordinates carry float precision
// (about 6e-8 relative); STL files are float32 anyway.
//
// Throws MeshError naming the file and the defect: missing file, not a regular file, unreadable or
// unknown format (with assimp's reason), a truncated binary STL (header triangle count against the file
// size, checked here before assimp sees the file), no triangles, non-finite (NaN/inf) coordinates (the
// vertex and its coordinates are named), or an invalid placement.
TriMesh load_mesh(const std::string& path, const MeshPlacement& placement = {});

// Write `mesh` as binary STL (little-endian float32, facet normals from the right-hand rule of each
// triangle's vertex order; a zero normal for a zero-area triangle). Coordinates are written as they are
// (the caller's unit; tiledem assets are in metres). Atomic: writes `path + ".tmp"` and renames it onto
// `path`, so a reader never sees a half-written file. Throws MeshError naming the path if the mesh has
// a triangle with an out-of-range index or the file cannot be written.
void save_stl(const TriMesh& mesh, const std::string& path);

}  // namespace tiledem
