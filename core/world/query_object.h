// Query objects that are not rendered: a mesh and a cloud sampled over its
// whole surface (a robot link, the gripper, or a held object the robot knows
// from its grasp). The pair generator draws some of its queries from a
// QueryObjectSampler instead of rendering a single view.
#pragma once

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/world/shapes.h"

namespace scn {

// A query object in its cloud-centroid frame Q: cloud_Q has mean ~0 and
// mesh_Q is the same surface moved by the same offset. Metres.
struct QueryObject {
  PointCloud cloud_Q;   // n x 3 float32
  TriangleMesh mesh_Q;  // the surface the labels are computed on
  ShapeCategory category = ShapeCategory::kUser;
  std::string name;
};

// Moves a cloud and its mesh (both in some frame L) to the cloud's centroid
// frame Q (X_LQ a pure translation by the cloud mean), as the engine's link
// query poses do (panda::LinkQueryPose).
QueryObject CentreOnCloud(const PointCloud& cloud_L, const TriangleMesh& mesh_L,
                          ShapeCategory category, std::string name);

// Draws query objects; thread-safe (const), deterministic in (seed, points).
class QueryObjectSampler {
 public:
  virtual ~QueryObjectSampler() = default;
  virtual absl::StatusOr<QueryObject> Sample(uint64_t seed, int points) const = 0;
};

}  // namespace scn
