// One training / benchmark example: a scene cloud, an object cloud and
// labelled query poses of that object in the scene. This is the unit that
// datasets store and that training and evaluation consume.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/world/shapes.h"

namespace scn {

// Query poses: row-major n x 7 float32 [tx ty tz qw qx qy qz]: the pose
// X_MQ of the query object's centroid frame Q in the model frame M
// (translation in metres, unit quaternion).
using PoseArray = Eigen::Matrix<float, Eigen::Dynamic, 7, Eigen::RowMajor>;

struct PairSample {
  uint64_t pair_index = 0;  // global index within its dataset
  uint64_t seed = 0;        // the seed this pair was generated from
  // Scene cloud in the model frame M (deprojected depth, occlusions
  // included), up to 32,768 points, table and objects; no query object.
  PointCloud scene_cloud_M;
  // Query object cloud, rendered alone, expressed in its centroid frame Q
  // (so its mean is ~0), 1,024 points.
  PointCloud object_cloud_Q;
  // The query object's mesh in Q (the mesh as rendered, moved by -c), kept
  // so baselines and label checks can use the true geometry.
  TriangleMesh object_mesh_Q;
  ShapeCategory object_category = ShapeCategory::kBox;
  std::string object_name;
  PoseArray poses;              // n x 7, X_MQ
  std::vector<uint8_t> labels;  // n, 1 = collision
  int num_scene_objects = 0;
  // Scene meshes in M (table excluded) for baselines and label checks.
  // Optional: datasets store them only with --store-scene-meshes.
  std::vector<TriangleMesh> scene_meshes_M;
  Pose X_MC = Pose::Identity();  // camera pose used for rendering
};

// Anything that yields pairs: dataset shards or the streaming generator.
class PairSource {
 public:
  virtual ~PairSource() = default;
  // Next pair; NotFound/OutOfRange when exhausted (finite sources).
  virtual absl::StatusOr<PairSample> Next() = 0;
  // Restarts a finite source from its first pair (no-op for streams).
  virtual absl::Status Rewind() = 0;
  // Number of pairs, or -1 for an endless stream.
  virtual int64_t size() const = 0;
};

// Whether a Next() status says the source ran out (OutOfRange, NotFound).
bool IsEndOfData(const absl::Status& status);

// The next pair, rewinding a finite source once when it runs out
// (OutOfRange or NotFound). FailedPrecondition for a source of no pairs.
absl::StatusOr<PairSample> NextWrapping(PairSource& source);

// Advances a finite source by n pairs modulo its size (rewinding as
// needed); for an endless source it reads n pairs.
absl::Status SkipPairs(PairSource& source, int64_t n);

}  // namespace scn
