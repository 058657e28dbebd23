// VTK XML output for ParaView and python vtk: granules as PolyData points (.vtp), wall surfaces as
// PolyData triangles (.vtp), and .pvd collections that make a time series of them. Data arrays are
// raw binary, appended (little- or big-endian as the host, header_type UInt64); every file is
// written atomically (atomic_file.h), so a viewer reloading during a run never reads half a frame.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "motion.h"
#include "particles.h"
#include "vec3.h"

namespace tiledem {

// Write the granules of `p` to `path` (.vtp): points = centres (m, world frame); point data
// `radius` (m), `diameter` (m, 2 x radius: the active scalar, so ParaView colours the granules by
// size when the file opens), `velocity` (m/s, 3 components), `angular_velocity` (rad/s, 3 components),
// `size_class`, `coordination`, `id`, `material` (index into `material_names`); field data
// `TimeValue` (s, the simulated time, which ParaView shows) and `material_names` (strings).
// Each granule is also a vertex cell, so ParaView draws points without a filter (use the
// Point Gaussian representation or a Glyph filter scaled by `radius` for spheres).
// `coordination` or `size_class` may be empty (written as zeros); any other array whose size is not
// p.size() is an error. Throws OutputError.
void write_granules_vtp(const std::string& path, const Particles& p, double time_s,
                        const std::vector<std::string>& material_names = {});

// A triangle surface for output only (so that the writer does not depend on the mesh and wall code): a
// wall's mesh, a box, a patch of a plane. The vertices are in whatever frame the owner says: a wall's
// drawing is kept in its body frame (walls_from_case.h) and moved into the world frame by to_world()
// at the wall's current pose; write_surfaces_vtp writes the vertices as given, as world coordinates.
struct SurfaceMesh {
  std::string name;
  std::vector<Vec3> vertices;                 // m (body frame of a wall, or world frame: see above)
  std::vector<std::array<int, 3>> triangles;  // vertex indices, counter-clockwise seen from outside
};

// Write surfaces to `path` (.vtp) as one PolyData of triangles: cell data `wall` (index into
// `surfaces`); field data `TimeValue` (s) and `wall_names`. Throws OutputError, also for a
// triangle index outside its surface's vertices.
void write_surfaces_vtp(const std::string& path, const std::vector<SurfaceMesh>& surfaces, double time_s);

// The inside faces of the box [lo, hi] (m, wall frame) as 12 triangles (10 with `open_top`: no +z
// face), normals pointing into the box, towards the granules.
SurfaceMesh box_surface(const std::string& name, const Vec3& lo, const Vec3& hi, bool open_top);

// A square patch of side 2 * half_size_m (m) of the plane through `point` (m) with normal `normal`
// (towards the granules, need not be unit): 2 triangles, for drawing an infinite plane wall.
SurfaceMesh plane_patch(const std::string& name, const Vec3& point, const Vec3& normal, double half_size_m);

// `surface` given in a wall frame, moved to the world frame by the rigid pose `world_from_wall`.
SurfaceMesh to_world(SurfaceMesh surface, const RigidState& world_from_wall);

// A .pvd collection file: the time series of datasets that ParaView opens as one animated source.
// Each add() rewrites the whole .pvd atomically, so it is always complete and always lists the
// frames that exist.
class PvdCollection {
 public:
  struct Entry {
    double time_s = 0;  // simulated time of the dataset, s
    std::string file;   // as written in the .pvd: relative to the .pvd's folder
    int part = 0;       // block index when several datasets share a time
  };

  // A collection written to `path`. With `keep_existing`, the entries of an existing .pvd at `path`
  // (one this class wrote) are read first, for a restarted run; otherwise the first add() replaces
  // any old file. Throws OutputError when keep_existing and the file exists but cannot be read.
  explicit PvdCollection(std::string path, bool keep_existing = false);

  // Append a dataset and rewrite the .pvd. `dataset_path` is taken relative to the .pvd's folder
  // when it is relative; an absolute path is made relative to that folder. Throws OutputError.
  void add(double time_s, const std::string& dataset_path, int part = 0);
  // Drop the entries later than `time_s` (s), e.g. frames past the checkpoint a run restarts from,
  // and rewrite the .pvd. Throws OutputError.
  void drop_after(double time_s);
  // Keep only the first `n` entries (those a checkpoint had written) and rewrite the .pvd. Throws OutputError.
  void keep_first(std::size_t n);

  const std::vector<Entry>& entries() const { return entries_; }
  const std::string& path() const { return path_; }

 private:
  void write() const;
  std::string path_;
  std::vector<Entry> entries_;
};

// Escape &, <, >, " and ' for an XML attribute value.
std::string xml_escape(const std::string& s);

}  // namespace tiledem
