// Robot links and the gripper as training query objects: the pair generator
// (core/world) asks a QueryObjectSampler for them, so training pairs show
// the model the queries the planner makes. Clouds are sampled over the whole
// mesh with the very functions the engine and the grasp benchmark use
// (panda::SampleLinkPointClouds, SampleGripperCloud); labels come from FCL
// on the same mesh (the pair generator's oracle).
#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "core/robot/link_geometry.h"
#include "core/world/query_object.h"

namespace scn::planning {

class RobotQueryObjects : public QueryObjectSampler {
 public:
  // `hand_share`: share of draws that are the hand with both fingers at an
  // opening drawn uniformly in [0, panda::kMaxOpening]; the rest are one of
  // link1..link7, the hand or a finger, uniformly. InvalidArgument for a
  // share outside [0, 1].
  static absl::StatusOr<std::shared_ptr<RobotQueryObjects>> Create(
      panda::LinkCollisionModel links, double hand_share = 0.3);

  // Frames: cloud_Q and mesh_Q in the cloud-centroid frame of the link (or
  // of the hand, for the gripper); category kRobot; name "panda-<link>" or
  // "panda-gripper". Deterministic in (seed, points).
  absl::StatusOr<QueryObject> Sample(uint64_t seed, int points) const override;

 private:
  RobotQueryObjects(panda::LinkCollisionModel links, double hand_share)
      : links_(std::move(links)), hand_share_(hand_share) {}
  panda::LinkCollisionModel links_;
  double hand_share_;
};

}  // namespace scn::planning
