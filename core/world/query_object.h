// Query objects that are not rendered: a mesh and a cloud sampled over its
// whole surface (a robot link, the gripper, or a held object the robot knows
// from its grasp). The pair generator draws some of its queries from a
// QueryObjectSampler instead of rendering a single view.
#pragma once

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/world/pair.h"  // PoseArray
#include "core/world/scene.h"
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

// A query object together with the poses to ask about it (instead of the
// generator's trajectory queries).
struct PosedQueries {
  QueryObject object;
  PoseArray poses_MQ;  // n x 7 [tx ty tz qw qx qy qz], X_MQ of the object's frame Q
};

// Draws gripper queries where a grasp planner asks them: the open gripper
// at (and near) antipodal grasps and pre-grasps of the scene's objects.
// Thread-safe (const), deterministic in (scene, seed, points, num_poses).
// An empty poses_MQ means the scene offered no grasp (the generator then
// falls back to its trajectory queries).
class GraspQuerySampler {
 public:
  virtual ~GraspQuerySampler() = default;
  // only_object >= 0: grasps of that scene object only (-1: of every object).
  virtual absl::StatusOr<PosedQueries> Sample(const Scene& scene, uint64_t seed, int points,
                                              int num_poses, int only_object) const = 0;
};

}  // namespace scn
