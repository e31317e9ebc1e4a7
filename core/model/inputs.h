// Network inputs computed on the CPU without libtorch: scene voxelisation
// and object resampling with farthest point sampling and ball query. The
// serving engine groups objects with these; the trainer runs them in its
// prefetch thread (with the query features of core/training/pair_inputs.h).
// All clouds are row-major n x 3 float32, metres.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/model/model_config.h"

namespace scn {

// Farthest point sampling over `n` points (xyz row-major): starts at index 0,
// then repeatedly takes the point farthest (squared Euclidean, float) from
// the chosen set; ties go to the lowest index. Returns m indices, m <= n.
std::vector<int32_t> FarthestPointSample(const float* xyz, int64_t n, int64_t m);

// Ball query: for each of the m centres, the first k indices i (in index
// order) of `points` with |p_i - c|^2 < radius^2. A ball with fewer hits
// repeats its first hit; a ball with none takes the nearest point.
// `out` is m x k, row-major. `hits` (m values, optional) receives how many
// leading entries of each row are distinct (1 to k): the rest repeat the
// first, so a max over the row can stop there.
void BallQuery(const float* points, int64_t n, const float* centres, int64_t m, float radius, int k,
               int32_t* out, int32_t* hits = nullptr);

// Scene: in-volume points relative to their fine voxel's centre.
struct SceneInput {
  std::vector<float> rel;      // n x 3, p - centre of its fine voxel
  std::vector<int32_t> voxel;  // n, flat fine voxel index, x-major
  int64_t size() const { return static_cast<int64_t>(voxel.size()); }
};
// Points outside [lower, upper) or non-finite are dropped; then, if more
// than config.scene_points remain, an evenly strided subset is kept.
SceneInput PrepareScene(const ModelConfig& config, const PointCloud& scene_M);

// Object: the cloud resampled to exactly config.object_points (evenly
// strided when larger, cycled when smaller; not re-centred: the cloud is in
// the query frame Q already) and grouped for SA1 and SA2.
struct ObjectInput {
  std::vector<float> g1;      // S1 x K1 x 3, neighbour - centroid (SA1)
  std::vector<float> c1;      // S1 x 3, SA1 centroids
  std::vector<float> g2;      // S2 x K2 x 3, SA1 centroid - SA2 centroid
  std::vector<int32_t> idx2;  // S2 x K2, neighbour index into the S1 centroids
  std::vector<float> c2;      // S2 x 3, SA2 centroids
  // Distinct leading neighbours per ball (BallQuery's hits): rows past them
  // repeat the first, so the max-pooled features need only these.
  std::vector<int32_t> n1;  // S1
  std::vector<int32_t> n2;  // S2
};
// InvalidArgument for an empty cloud or non-finite points.
absl::StatusOr<ObjectInput> PrepareObject(const ModelConfig& config, const PointCloud& object_Q);

}  // namespace scn
