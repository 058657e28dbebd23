// Narrow-band signed (or unsigned, for shells) distance fields of triangle meshes, for mesh walls.
// Built with OpenVDB (meshToVolume) on a regular grid of cubic voxels in the mesh's body frame; sampled
// by trilinear interpolation. OpenVDB stays inside distance_field.cpp (pimpl): this header pulls in no
// OpenVDB or TBB types. See docs/walls.md for accuracy at edges and corners and for sizing the band.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mesh.h"
#include "sdf_cell.h"
#include "vec3.h"

namespace tiledem {

// How to build a distance field.
struct SdfOptions {
  // Edge of one cubic voxel, m. Distances are exact to float precision on flat faces; edges and corners
  // are rounded by about one voxel (docs/walls.md), so take it at most ~1/4 of the smallest granule
  // radius when granules meet edges.
  double voxel_m = 0;
  // Half width of the narrow band on the open side (outside a closed mesh; both sides of a shell),
  // in voxels. A sample needs all 8 voxels of its interpolation cell in the band, and they lie up to
  // sqrt(3) voxels further from the surface than the point, so samples are guaranteed where the granule
  // centre is less than (half_band_voxels - sqrt(3)) voxels from the surface (half_band_m()). The band
  // must therefore cover  (r_max + contact range [+ thickness/2 for a shell]) / voxel_m + sqrt(3);
  // half_band_voxels_for() computes it. OpenVDB's default level-set half width is 3.
  double half_band_voxels = 3;
  // Half width of the band inside the solid, voxels (closed meshes only; 0: same as half_band_voxels).
  // A granule centre enters the solid only when its overlap exceeds its radius, so a few voxels do;
  // deeper than this inside, sample() reports "outside the band".
  double interior_band_voxels = 0;
  // Open surface (a sheet, a funnel of zero thickness): the field holds the unsigned distance to the
  // triangles and a wall made from it is a plate of thickness `thickness_m` centred on the surface.
  bool shell = false;
  double thickness_m = 0;  // shell plate thickness, m (contact at unsigned distance - thickness/2)
  // OpenVDB's renormalisation pass (closed meshes): one smoothing step of the field meant for meshes
  // with self-intersecting or overlapping parts. Off by default: it lowers every value by 1e-7 (in m
  // here) and pulls values near edges below the exact distance; with it off, voxel values are exact
  // distances to the nearest triangle (float precision). Turn it on only for overlapping shells.
  bool renormalize = false;
  // Replace every voxel value by the exact distance to the nearest triangle (a bounding-volume search,
  // seeded with OpenVDB's value, which is the distance to *a* triangle and so an upper bound). OpenVDB
  // fills the band outwards from the surface by trying the triangles its neighbours found nearest; on
  // meshes whose triangles are small against the voxel (fine tessellations, fillets, poles of a UV
  // sphere) that misses the nearest one and overestimates by up to ~0.35 voxel two voxels out. On by
  // default; the band is built one voxel wider and trimmed back so that no voxel within the band is
  // lost to that overestimate.
  bool exact_distances = true;
  // Progress of a build, for people watching (not part of the cache key): called with the phase
  // ("voxelising", "exact distances") and the fraction of it done (0 to 1, increasing within a phase),
  // at most once per percent, one call at a time (from any of the build's threads). Empty: silent.
  std::function<void(const std::string& phase, double fraction)> progress;
};

// Band half width (voxels) that lets a granule of radius `r_max_m` be seen from `range_m` before
// contact, for voxel edge `voxel_m` (all m): ceil((r_max + range + thickness/2) / voxel) + 2 (>= the
// sqrt(3) voxels of the stencil), and never below 3.
double half_band_voxels_for(double voxel_m, double r_max_m, double range_m, double shell_thickness_m = 0);

// A distance field in the body frame of its mesh. Immutable after construction; sample() may be called
// concurrently from any number of threads.
class DistanceField {
 public:
  // Build from `mesh` (vertices in m, body frame). Closed meshes give a signed field (negative inside
  // the solid; the sign comes from a flood fill, not from triangle orientation); `opt.shell` gives an
  // unsigned one. Throws MeshError (empty mesh, bad index, closed-mesh build with no inside, out of
  // memory), std::invalid_argument (bad options) and InterruptedError (interrupt.h: Ctrl-C during the
  // build). Any voxel size > 0 works: below 1 mm OpenVDB builds in a unit 2^k times larger (its
  // transforms refuse scales near 1e-5) and the values are scaled back exactly.
  DistanceField(const TriMesh& mesh, const SdfOptions& opt);
  ~DistanceField();
  DistanceField(DistanceField&&) noexcept;
  DistanceField& operator=(DistanceField&&) noexcept;
  DistanceField(const DistanceField&) = delete;
  DistanceField& operator=(const DistanceField&) = delete;

  // Build, or read from `cache_dir` when a field of the same mesh content (vertex and triangle bytes),
  // voxel size, band and shell settings was built before. The file is `cache_dir/sdf_<16 hex>.vdb`
  // (FNV-1a 64 of all of those and the OpenVDB version); it is written to a temporary file and renamed,
  // so concurrent runs never see half a file. A cache file that cannot be read, or whose stored key or
  // content checksum does not match, is rebuilt and rewritten with a warning; a cache directory that
  // cannot be written only warns. Warnings go to `*warning` (appended, one per line) when given, else to
  // stderr. Empty `cache_dir`: always build. `*from_cache` (if given) tells whether the file was used.
  static std::shared_ptr<const DistanceField> build_or_load(const TriMesh& mesh, const SdfOptions& opt,
                                                            const std::string& cache_dir,
                                                            bool* from_cache = nullptr,
                                                            std::string* warning = nullptr);

  // Memory the build of this field takes at its peak, bytes (an estimate, before anything is built): the
  // band's voxels over the mesh area, each 8^3 leaf of 4-byte floats partly filled (the band is rounded
  // out to whole leaves), times the build's extra grids (OpenVDB's int32 index grid beside the distance
  // grid). Throws what the constructor throws for bad options or meshes.
  static double estimate_build_bytes(const TriMesh& mesh, const SdfOptions& opt);

  // The cache file name build_or_load uses for this mesh and these options (no directory).
  static std::string cache_file_name(const TriMesh& mesh, const SdfOptions& opt);

  // Distance at body-frame point `p_body` (m): trilinear interpolation of the voxel values, in m.
  // Closed mesh: signed, negative inside the solid. Shell: unsigned distance to the triangles (the
  // caller subtracts thickness/2). `normal` is the unit normal pointing away from the surface (outward
  // for a closed mesh, away from the sheet for a shell), body frame: the normalised gradient of the
  // interpolant; where that gradient is shorter than 0.25 (on a ridge of the field) it is replaced by
  // a central difference over +-1 voxel. Returns false when the point lies outside the narrow band (any
  // of the 8 stencil voxels inactive) or no direction exists (a point exactly on a medial ridge, e.g.
  // mid-way inside a thin plate); then `phi_m` holds the clamped value (+band outside, -band inside the
  // solid) and `normal` is zero. Thread-safe, lock-free; one cached OpenVDB accessor per thread per field.
  bool sample(const Vec3& p_body, double& phi_m, Vec3& normal) const;
  // The same, reading the 8 voxel values from `cell` when p_body lies in the cell it holds, and leaving
  // there the cell this sample read (when all its voxels are active). The values are the same floats
  // as the tree's, so the result is the same bit for bit; a point that stays in one cell (a granule
  // creeps 1e-4 of a voxel per step) is then answered without touching the tree (a 42 MiB field does
  // not stay in the cache between steps). `cell` must have come from this field (or be fresh).
  bool sample(const Vec3& p_body, double& phi_m, Vec3& normal, SdfCell& cell) const;

  double voxel_size() const;         // voxel edge, m
  // Distance from the surface (m) within which sample() is guaranteed to succeed on the open side:
  // (half_band_voxels - sqrt(3)) voxels.
  double half_band_m() const;
  double interior_band_m() const;    // the same inside the solid, m (0 for shells)
  bool shell() const;                // unsigned field of an open surface
  double thickness_m() const;        // shell thickness, m (0 for closed meshes)
  const SdfOptions& options() const;
  std::uint64_t active_voxels() const;  // voxels holding a distance value
  std::uint64_t memory_bytes() const;   // memory held by the voxel tree, bytes
  double build_seconds() const;         // wall time this object took to build (or to read from cache), s
  // Body-frame bounding box of the active voxels, m (empty field: lo > hi).
  void bounds(Vec3& lo_m, Vec3& hi_m) const;

 private:
  DistanceField();
  void build(const TriMesh& mesh, const SdfOptions& opt);  // the constructor's work
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Dense fields as OpenVDB grids (written here, where OpenVDB already is) ------------------------

// Cell-centred scalar fields on a regular nx x ny x nz grid (values[(k * ny + j) * nx + i] at the centre
// origin_m + (i + 0.5, j + 0.5, k + 0.5) * spacing_m, m) written to `path` as one OpenVDB float grid per
// field (class fog volume, the transform maps index (i, j, k) to that centre; zero cells are left
// inactive, i.e. background 0). Throws std::runtime_error naming the file when it cannot be written,
// std::invalid_argument when an array has the wrong length.
void write_dense_vdb(const std::string& path, int nx, int ny, int nz, const Vec3& origin_m, const Vec3& spacing_m,
                     const std::vector<std::pair<std::string, const std::vector<double>*>>& fields);
// The field `name` of such a file back on its nx x ny x nz grid (for tests and tools). Throws
// std::runtime_error naming the file or the missing grid.
std::vector<double> read_dense_vdb(const std::string& path, const std::string& name, int nx, int ny, int nz);

}  // namespace tiledem
