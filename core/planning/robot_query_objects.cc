#include "core/planning/robot_query_objects.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/planning/grasp_sampler.h"
#include "core/planning/gripper.h"
#include "core/world/queries.h"

namespace scn::planning {
namespace {
// The stream of the part draw (GripperGraspQueryOptions::part_share).
constexpr uint64_t kPartStream = 0x6d69782d76350001ull;
}  // namespace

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

absl::StatusOr<std::shared_ptr<GripperGraspQueries>> GripperGraspQueries::Create(
    panda::LinkCollisionModel links, GripperGraspQueryOptions o) {
  if (!(o.min_opening > 0 && o.min_opening <= panda::kMaxOpening) || o.grasps_per_object < 1 ||
      !(o.part_share >= 0 && o.part_share <= 1) ||
      !(o.hand_part_share >= 0 && o.hand_part_share <= 1) ||
      !(o.min_pregrasp_offset >= 0 && o.min_pregrasp_offset <= o.max_pregrasp_offset) ||
      !(o.jitter_share >= 0 && o.jitter_share <= 1) || !(o.jitter_translation >= 0) ||
      !(o.jitter_rotation >= 0)) {
    return absl::InvalidArgumentError(
        "GripperGraspQueries: min_opening in (0, max opening], grasps_per_object >= 1, "
        "0 <= min <= max pre-grasp offset, jitter, part and hand-part shares in [0, 1], "
        "jitters >= 0");
  }
  return std::shared_ptr<GripperGraspQueries>(new GripperGraspQueries(std::move(links), o));
}

absl::StatusOr<PosedQueries> GripperGraspQueries::Sample(const Scene& scene, uint64_t seed,
                                                         int points, int num_poses,
                                                         int only_object) const {
  if (points < 1 || num_poses < 0)
    return absl::InvalidArgumentError("GripperGraspQueries: points >= 1, num_poses >= 0");
  const GripperGraspQueryOptions& o = options_;
  Rng rng(seed);
  const double opening = rng.Uniform(o.min_opening, panda::kMaxOpening);
  SCN_ASSIGN_OR_RETURN(const Gripper gripper, Gripper::Create(links_, opening));
  const PointCloud cloud_H = SampleGripperCloud(gripper, points, rng.NextU64());
  PosedQueries out;
  out.object = CentreOnCloud(cloud_H, gripper.mesh_H(), ShapeCategory::kRobot,
                             absl::StrFormat("panda-gripper-grasp-%.3f", opening));
  Pose X_HQ(Eigen::Translation3d(cloud_H.colwise().mean().transpose().cast<double>()));
  Rng part_rng(Rng::Mix(seed, kPartStream));
  if (part_rng.Uniform() < o.part_share) {
    // One part alone, placed in H as the arm's kinematics place it.
    const double u = part_rng.Uniform();
    const panda::Link link = u < o.hand_part_share             ? panda::Link::kHand
                             : u < (1 + o.hand_part_share) / 2 ? panda::Link::kLeftFinger
                                                               : panda::Link::kRightFinger;
    const Pose X_HP = link == panda::Link::kHand         ? Pose::Identity()
                      : link == panda::Link::kLeftFinger ? gripper.X_HLeftFinger()
                                                         : gripper.X_HRightFinger();
    SCN_ASSIGN_OR_RETURN(const panda::LinkPointClouds clouds,
                         panda::SampleLinkPointClouds(links_, points, part_rng.NextU64()));
    const panda::LinkPointCloud* cloud = nullptr;
    for (const panda::LinkPointCloud& c : clouds) {
      if (c.link == link) cloud = &c;
    }
    if (cloud == nullptr) return absl::InternalError("GripperGraspQueries: no cloud for a part");
    out.object =
        CentreOnCloud(cloud->points_L, links_.shape(link).mesh_L, ShapeCategory::kRobot,
                      absl::StrFormat("panda-%s-grasp-%.3f", panda::LinkName(link), opening));
    X_HQ = panda::LinkQueryPose(X_HP, cloud->centroid_L);
  }

  // Grasps of every object, in M (the scene's world frame).
  AntipodalSamplerOptions sampler;
  sampler.num_grasps = o.grasps_per_object;
  std::vector<Pose> grasps_M;
  for (size_t j = 0; j < scene.objects.size(); ++j) {
    if (only_object >= 0 && static_cast<int>(j) != only_object) continue;
    const SceneObject& obj = scene.objects[j];
    auto grasps = SampleAntipodalGrasps(obj.model->mesh_O, gripper, sampler,
                                        Rng::Mix(seed, static_cast<uint64_t>(j) + 1));
    if (!grasps.ok()) return grasps.status();
    for (const Grasp& g : *grasps) {
      const Pose X_MH = obj.X_WO * g.X_OH;
      if (X_MH.linear()(2, 2) > 0) continue;  // approaching from below the horizontal
      grasps_M.push_back(X_MH);
    }
  }
  if (grasps_M.empty() || num_poses == 0) return out;
  out.poses_MQ.resize(num_poses, 7);
  for (int i = 0; i < num_poses; ++i) {
    // Alternate grasp and pre-grasp through the grasps, in a shuffled order.
    const Pose& X_MH_grasp = grasps_M[rng.UniformInt(0, static_cast<int64_t>(grasps_M.size()) - 1)];
    Pose X_MH = i % 2 == 0 ? X_MH_grasp
                           : X_MH_grasp * PreGraspPose(Pose::Identity(),
                                                       rng.Uniform(o.min_pregrasp_offset,
                                                                   o.max_pregrasp_offset));
    if (rng.Uniform() < o.jitter_share) {
      const Vec3 dt(rng.Normal() * o.jitter_translation, rng.Normal() * o.jitter_translation,
                    rng.Normal() * o.jitter_translation);
      const Vec3 axis(rng.Normal(), rng.Normal(), rng.Normal());
      X_MH = Pose(Eigen::Translation3d(dt)) * X_MH;
      X_MH.linear() = AxisAngle(axis, rng.Normal() * o.jitter_rotation) * X_MH.linear();
    }
    SetPoseRow(X_MH * X_HQ, i, &out.poses_MQ);
  }
  return out;
}

}  // namespace scn::planning
