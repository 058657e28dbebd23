// A wall whose surface is a triangle mesh, seen through its distance field (geometry/distance_field.h)
// in the wall (body) frame, moved rigidly by the Wall's motion (or set at its placement). Closed meshes are solids (granules live
// where the field is positive); shells are plates of the field's thickness centred on the open surface.
// Accuracy at edges and corners, band sizing and how to split a die: docs/walls.md.
#pragma once
#include <memory>

#include "distance_field.h"
#include "wall.h"

namespace tiledem {

class MeshWall : public Wall {
 public:
  // `field` is in the wall frame: a body point b is at state().to_world(b). Throws std::invalid_argument
  // on a null field.
  explicit MeshWall(std::shared_ptr<const DistanceField> field);

  // Nearest surface point for a granule of radius r (m) centred at world point c (m), at the pose of the
  // last set_time() (state()). gap = phi - r (shell: phi - thickness/2 - r, phi the unsigned distance), normal
  // from the wall towards the granule centre, point = c - (gap + r) normal on the surface, velocity of
  // the wall material there (world frame). Returns false when gap > range, or when the centre is outside
  // the field's band (see max_reach_m) or on a medial ridge of the field. Thread-safe.
  bool query(const Vec3& c, double r, double range, SurfacePoint& out) const override;

  // query(), skipping the sample of a centre that provably cannot touch (Wall::query_memo). The bound:
  // a sample that succeeds (all 8 voxels of its cell active) is the trilinear interpolant of the voxel
  // values of its cell, and with exact distances (SdfOptions::exact_distances, the runner's default)
  // every active value is the exact signed (closed mesh) or unsigned (shell) distance D to the
  // triangles, rounded to float. An exact distance is 1-Lipschitz, so neighbouring voxel values
  // differ by at most h along each axis; each partial derivative of the trilinear interpolant T of
  // the exact D at all voxels is a convex combination of such differences over h, so |dT/dx_a| <= 1,
  // and T is continuous across cells: |T(b1) - T(b0)| <= |b1 - b0|_1 along an axis-parallel path. The
  // voxels beyond the band hold the clamped background (+-(band + 1) h, inactive), which is not
  // 1-Lipschitz against its neighbours (jumps up to 2 h), but a cell that reads one of them fails the
  // sample ("no contact"), and a cell of active voxels is T itself up to the float rounding of its
  // values (at most 2^-24 of the band's largest |value| each). So a sample at b1 either fails or gives
  // dist(b1) >= dist(b0) - |b1 - b0|_1 - 2 eps: when |b1 - b0|_1 + slack < dist(b0) - r - range the
  // query would return false, and the sample is skipped. slack = 1e-6 (band + 2) h covers 2 eps (4e-7
  // of it) with room for the double arithmetic (the body-frame map, the interpolation: ~1e-16
  // relative). A field built without exact distances (OpenVDB's values overestimate by up to 0.35 h
  // off the surface: not Lipschitz) never skips. Bit-identical to query(): a skipped candidate gives
  // no contact either way. A sample it does make reads its cell's 8 values from memo.cell while the
  // centre stays in that cell (DistanceField::sample with a cell: the same values, the same result).
  // The trilinear sample is 1-Lipschitz per axis only (Wall::gap_lipschitz_per_axis).
  bool gap_lipschitz_per_axis() const override { return true; }
  bool query_memo(const Vec3& c, double r, double range, SurfacePoint& out, WallMemo& memo,
                  bool& skipped) const override;

  // The slack of the skip's bound (m), negative when the field does not allow skipping.
  double skip_slack_m() const { return skip_slack_m_; }

  // Largest r + range (m) that query() sees reliably: the usable band minus half the shell thickness.
  // The engine should refuse granules with r_max + range above it (build the field with a wider band,
  // see half_band_voxels_for).
  double max_reach_m() const;

  // The distance field, in the wall frame (shared: several walls may use one field).
  const DistanceField& field() const { return *field_; }
  const std::shared_ptr<const DistanceField>& field_ptr() const { return field_; }

 private:
  // The distance from the centre to the wall surface at body-frame point b (false: no sample).
  bool centre_distance(const Vec3& b, double& dist, Vec3& n_wall, SdfCell* cell = nullptr) const;
  // Fill `out` for a granule of radius r at world centre c, body-frame distance `dist` and normal.
  void fill(const Vec3& c, double r, double dist, const Vec3& n_wall, SurfacePoint& out) const;
  std::shared_ptr<const DistanceField> field_;
  double skip_slack_m_ = -1;
};

}  // namespace tiledem
