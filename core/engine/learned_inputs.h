// What the learned checker feeds its network, in one place: the scene
// points it keeps, the object cloud it resamples and the 9 pose features of
// a query. The torch-free CPU engine (learned_checker.cc) and the libtorch
// device checker (core/checkers/torch_checker.cc) both call these, so that on
// the same model they see the same points and poses and their answers agree
// to float rounding.
//
// Frames and units as in collision_checker.h: scene clouds in the model
// frame M, object clouds in their frame O, metres, row-major float32.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/pose_rows.h"
#include "core/geometry/types.h"
#include "core/model/model_config.h"

namespace scn {

// The scene points kept for the encoder, relative to their fine voxel's
// centre and sorted by fine voxel.
struct SortedScene {
  std::vector<float> rel;      // m x 3
  std::vector<int32_t> voxel;  // m, flat fine voxel index (x-major), non-decreasing
  std::vector<int32_t> start;  // V_fine + 1 offsets into the rows
  int64_t in_volume = 0;       // points of the input inside the volume
  int64_t size() const { return static_cast<int64_t>(voxel.size()); }
};

// Keeps the points of cloud_M (n x 3) inside the model volume [lower,
// upper); when more than `budget` remain, a uniform subset of `budget` of
// them in input order, seeded by (seed, count) so the same cloud always
// keeps the same points.
void SampleScene(const ModelConfig& config, int64_t budget, uint64_t seed, const float* cloud_M,
                 int64_t n, SortedScene* out);

// An object cloud centred on its centroid and resampled to exactly
// config.object_points: as given when the count matches, cycled (point i
// mod n) when fewer, a seeded uniform subset in input order when more.
struct SampledObject {
  Vec3 centroid_O = Vec3::Zero();
  PointCloud centred;  // object_points x 3, in O minus the centroid
};
// InvalidArgument when a point lies more than 100 m from the centroid (a
// unit or frame mistake whose squared distances would overflow float).
absl::StatusOr<SampledObject> SampleObject(const ModelConfig& config, uint64_t seed,
                                           const float* cloud_O, int64_t n);

// The coarse grid poses are scored in.
struct QueryGeometry {
  Aabb volume;  // the model volume [lower, upper)
  Vec3 lower, coarse;
  std::array<int, 3> dims;
};
QueryGeometry QueryGeometryOf(const ModelConfig& config);

// The 9 network features of pose X_MO (a row of 12, collision_checker.h)
// for an object with centroid c: the query position t = R c + t_MO relative
// to its coarse voxel's centre, then R's first two columns; and that voxel.
// False when out of volume (CentroidInVolume, core/geometry/pose_rows.h,
// every checker's rule). Inside the volume the voxel index is clamped to the
// grid, so float rounding at the upper faces cannot make a pose that rule
// keeps fall out of the grid.
// Inline: it runs once per pose in the scoring loops.
inline bool PoseFeatures(const QueryGeometry& g, const float* p, const Vec3& c, float* f,
                         int32_t* voxel) {
  double t[3];
  if (!CentroidInVolume(p, c, g.volume, t)) return false;
  int cell[3];
  for (int r = 0; r < 3; ++r) {
    const double u = std::floor((t[r] - g.lower[r]) / g.coarse[r]);
    cell[r] = static_cast<int>(std::clamp(u, 0.0, static_cast<double>(g.dims[r] - 1)));
  }
  for (int r = 0; r < 3; ++r)
    f[r] = static_cast<float>(t[r] - (g.lower[r] + (cell[r] + 0.5) * g.coarse[r]));
  f[3] = p[0];
  f[4] = p[3];
  f[5] = p[6];
  f[6] = p[1];
  f[7] = p[4];
  f[8] = p[7];
  *voxel = (cell[0] * g.dims[1] + cell[1]) * g.dims[2] + cell[2];
  return true;
}

}  // namespace scn
