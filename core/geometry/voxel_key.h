// One int64 key per voxel of a grid of cubic cells: 21 bits per axis, so
// indices wrap every 2^21 cells (20 km at 1 cm), far past any workspace.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/geometry/types.h"

namespace scn {

inline int64_t VoxelKey(int64_t x, int64_t y, int64_t z) {
  return (x & 0x1FFFFF) | ((y & 0x1FFFFF) << 21) | ((z & 0x1FFFFF) << 42);
}

// The key of the cell (of edge `cell`, m) holding p.
inline int64_t VoxelKeyOf(const Vec3& p, double cell) {
  return VoxelKey(static_cast<int64_t>(std::floor(p.x() / cell)),
                  static_cast<int64_t>(std::floor(p.y() / cell)),
                  static_cast<int64_t>(std::floor(p.z() / cell)));
}

}  // namespace scn
