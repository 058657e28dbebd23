// Mesh walls: distance-field queries in the wall frame, results mapped back to the world frame.
#include "mesh_wall.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace tiledem {

MeshWall::MeshWall(std::shared_ptr<const DistanceField> field) : field_(std::move(field)) {
  if (!field_) throw std::invalid_argument("MeshWall: null distance field");
  // The skip's slack (query_memo, mesh_wall.h): the largest |value| stored is the background, (band + 1)
  // voxels with exact distances (distance_field.cpp builds the band one voxel wider)
  const SdfOptions& o = field_->options();
  const double band = std::max(o.half_band_voxels, o.interior_band_voxels);
  skip_slack_m_ = o.exact_distances ? 1e-6 * (band + 2) * field_->voxel_size() : -1.0;
}

bool MeshWall::centre_distance(const Vec3& b, double& dist, Vec3& n_wall, SdfCell* cell) const {
  double phi;
  if (!(cell ? field_->sample(b, phi, n_wall, *cell) : field_->sample(b, phi, n_wall))) return false;
  // Distance from the centre to the wall surface: a shell is a plate of the field's thickness around the
  // mid-surface, and the unsigned field's gradient already points from the sheet to the granule side
  dist = field_->shell() ? phi - 0.5 * field_->thickness_m() : phi;
  return true;
}

void MeshWall::fill(const Vec3& c, double r, double dist, const Vec3& n_wall, SurfacePoint& out) const {
  // Back to the world frame
  const Vec3 n_world = state().orientation.rotate(n_wall);
  out.gap = dist - r;
  out.normal = n_world;
  out.point = c - dist * n_world;
  out.velocity = velocity_at(out.point);
}

bool MeshWall::query(const Vec3& c, double r, double range, SurfacePoint& out) const {
  // Granule centre in the wall frame, distance and normal there
  double dist;
  Vec3 n_wall;
  if (!centre_distance(state().to_body(c), dist, n_wall)) return false;
  if (dist - r > range) return false;
  fill(c, r, dist, n_wall, out);
  return true;
}

bool MeshWall::query_memo(const Vec3& c, double r, double range, SurfacePoint& out, WallMemo& memo,
                          bool& skipped) const {
  const Vec3 b = state().to_body(c);
  // The bound (mesh_wall.h): moved (L1, body frame) + slack below the stored distance less r + range.
  // A memo of -inf never skips; a NaN centre fails the comparison and is sampled.
  const double moved = std::fabs(b.x - (double)memo.bx) + std::fabs(b.y - (double)memo.by) + std::fabs(b.z - (double)memo.bz);
  if (moved + skip_slack_m_ < (double)memo.dist - r - range && skip_slack_m_ >= 0) {
    skipped = true;
    return false;
  }
  skipped = false;
  memo.dist = -std::numeric_limits<float>::infinity();
  double dist;
  Vec3 n_wall;
  if (!centre_distance(b, dist, n_wall, &memo.cell)) return false;
  if (dist - r > range) {
    // Far: keep the centre (float) and a lower bound of its distance, less the centre's rounding,
    // rounded down to a float
    memo.bx = (float)b.x, memo.by = (float)b.y, memo.bz = (float)b.z;
    const double lower = dist - (std::fabs(b.x - (double)memo.bx) + std::fabs(b.y - (double)memo.by) +
                                 std::fabs(b.z - (double)memo.bz));
    float d = (float)lower;
    if ((double)d > lower) d = std::nextafter(d, -std::numeric_limits<float>::infinity());
    memo.dist = d;
    return false;
  }
  fill(c, r, dist, n_wall, out);
  return true;
}

double MeshWall::max_reach_m() const { return field_->half_band_m() - 0.5 * field_->thickness_m(); }

}  // namespace tiledem
