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

// The open gripper at grasps of a scene's objects, as grasp selection asks
// about it: antipodal grasps sampled on each object's true mesh (free of
// that object alone, approaching from the horizontal or above), each at the
// grasp and at a pre-grasp backed off along the approach, half of them
// jittered (translation and rotation) so the model also sees the poses
// around a grasp. Labels come from the pair generator's FCL oracle on the
// gripper mesh, table and every object included.
//
// part_share > 0: that share of draws asks about one part of the gripper
// alone at the same poses, the hand link or a finger, with the cloud the
// engine's configuration queries use for that link
// (panda::SampleLinkPointClouds): the arm check grasp selection makes at
// the grasp and pre-grasp configurations, where the hand is the link that
// decides most plans.
struct GripperGraspQueryOptions {
  double min_opening = 0.07;  // m; the opening is uniform in [min, panda::kMaxOpening]
  int grasps_per_object = 12;
  double min_pregrasp_offset = 0.02, max_pregrasp_offset = 0.10;  // m
  double jitter_share = 0.5;
  double jitter_translation = 0.01;  // m, std-dev per axis
  double jitter_rotation = 0.08;     // rad, std-dev of the axis-angle
  double part_share = 0;             // of draws: one part alone (see above)
  double hand_part_share = 0.5;      // of part draws: the hand; the rest a finger, evenly
};

class GripperGraspQueries : public GraspQuerySampler {
 public:
  // InvalidArgument for options out of range.
  static absl::StatusOr<std::shared_ptr<GripperGraspQueries>> Create(
      panda::LinkCollisionModel links, GripperGraspQueryOptions options = {});

  // object: the gripper in its cloud-centroid frame Q, category kRobot,
  // name "panda-gripper-grasp-<opening>" (a part alone:
  // "panda-<link>-grasp-<opening>", Q the centroid frame of the link's
  // cloud); poses X_MQ, num_poses of them (cycling through the grasps), or
  // none when no object gave a grasp. The part draw has a stream of its own:
  // with part_share 0 the queries are what they were before it existed.
  absl::StatusOr<PosedQueries> Sample(const Scene& scene, uint64_t seed, int points, int num_poses,
                                      int only_object) const override;

 private:
  GripperGraspQueries(panda::LinkCollisionModel links, GripperGraspQueryOptions options)
      : links_(std::move(links)), options_(options) {}
  panda::LinkCollisionModel links_;
  GripperGraspQueryOptions options_;
};

}  // namespace scn::planning
