// The interpolation cell a distance-field sample used last (DistanceField::sample with a cell), kept by a
// caller that samples near one point step after step (a granule beside a mesh wall).
#pragma once
#include <cstdint>

namespace tiledem {

struct SdfCell {
  std::int32_t i = 0, j = 0, k = 0;  // index of the cell's lowest voxel (voxel centres at integers)
  std::int32_t valid = 0;            // 1: c holds that cell's 8 values, all active
  float c[8] = {};                   // the values, c[4 a + 2 b + d] at voxel (i + a, j + b, k + d), m
};

}  // namespace tiledem
