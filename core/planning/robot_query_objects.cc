#include "core/planning/robot_query_objects.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/planning/gripper.h"

namespace scn::planning {

absl::StatusOr<std::shared_ptr<RobotQueryObjects>> RobotQueryObjects::Create(
    panda::LinkCollisionModel links, double hand_share) {
  if (!(hand_share >= 0.0 && hand_share <= 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("RobotQueryObjects: hand_share ", hand_share, " outside [0, 1]"));
  return std::shared_ptr<RobotQueryObjects>(new RobotQueryObjects(std::move(links), hand_share));
}

absl::StatusOr<QueryObject> RobotQueryObjects::Sample(uint64_t seed, int points) const {
  if (points < 1)
    return absl::InvalidArgumentError(absl::StrCat("RobotQueryObjects: points ", points, " < 1"));
  Rng rng(seed);
  if (rng.Uniform() < hand_share_) {
    const double opening = rng.Uniform(0.0, panda::kMaxOpening);
    SCN_ASSIGN_OR_RETURN(const Gripper gripper, Gripper::Create(links_, opening));
    const PointCloud cloud_H = SampleGripperCloud(gripper, points, rng.NextU64());
    return CentreOnCloud(cloud_H, gripper.mesh_H(), ShapeCategory::kRobot,
                         absl::StrFormat("panda-gripper-%.3f", opening));
  }
  // link1..link7, hand, left finger (the right finger is the same shape).
  const int k = static_cast<int>(rng.UniformInt(0, panda::kNumLearnedLinks - 2));
  const panda::Link link = panda::kLearnedLinks[k];
  SCN_ASSIGN_OR_RETURN(const panda::LinkPointClouds clouds,
                       panda::SampleLinkPointClouds(links_, points, rng.NextU64()));
  return CentreOnCloud(clouds[k].points_L, links_.shape(link).mesh_L, ShapeCategory::kRobot,
                       absl::StrCat("panda-", panda::LinkName(link)));
}

}  // namespace scn::planning
