// A grid over a box that answers, for any position in it, a lower bound on
// the distance to the nearest point of a cloud: what a cull needs to say
// "nothing of this cloud can be within r of here" without a search.
//
// Each cell keeps the exact Euclidean distance from its centre to the
// nearest occupied cell's centre (a separable distance transform over the
// cells), less one cell diagonal (the position and the point may each lie
// anywhere in their cells), rounded down to the storage unit: so for any
// position x in the box and any cloud point p in it,
//   LowerBound(x) <= |x - p|.
// Points outside the box are not part of the cloud here (a caller whose
// cloud was cropped to the box means exactly that). An empty cloud bounds
// every distance by max_distance().
//
// Units: metres. Storage: one byte a cell, in units of `unit` (default
// 1 cm, so distances saturate at 2.55 m, which is still a lower bound).
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn {

class DistanceBoundGrid {
 public:
  // InvalidArgument for a box that is empty or not finite, a cell size or
  // unit that is not positive and finite, more than 2^26 cells, a null
  // cloud with n > 0 or n < 0. Non-finite points are skipped.
  static absl::StatusOr<DistanceBoundGrid> Build(const float* points, int64_t n, const Aabb& box,
                                                 double cell_m, double unit_m = 0.01);

  // The bound at x (metres); 0 outside the box (no claim there).
  double LowerBound(const double* x) const;
  double LowerBound(const Vec3& x) const { return LowerBound(x.data()); }

  const Aabb& box() const { return box_; }
  double cell() const { return cell_; }
  int64_t occupied_cells() const { return occupied_; }
  size_t bytes() const { return sizeof(*this) + bound_.size(); }
  // The largest bound one cell can hold (255 units).
  double max_distance() const { return 255 * unit_; }

 private:
  DistanceBoundGrid() = default;
  Aabb box_;
  double cell_ = 0, unit_ = 0;
  int dims_[3] = {0, 0, 0};
  int64_t occupied_ = 0;
  std::vector<uint8_t> bound_;  // x-major cells
};

}  // namespace scn
