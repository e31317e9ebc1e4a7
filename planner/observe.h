// What the planner process sees: a depth frame from the robot driver turned
// into core/planning's Perception by core/perception (the robot removed by
// its link geometry at the joint state stamped on the frame; no simulator
// labels or ground truth are read, except by ObserveWithMasks, which only
// the simulation-only given-grasps protocol calls).
//
// Frames: B the robot base. Background = the table and the points above it
// in no object cluster; objects = the clusters, each with normals towards
// the camera. Points outside the workspace crop are left out.
#pragma once

#include "absl/status/statusor.h"
#include "client/robot_driver.h"
#include "core/perception/perceive.h"
#include "core/planning/rearrangement_policy.h"

namespace scn::planner {

struct Observation {
  planning::Perception perception;
  perception::PerceptionResult result;  // stage counts, times and pixel labels
  perception::DepthFrame frame;
  // SIMULATION ONLY (ObserveWithMasks): the simulator's id of each of
  // perception.objects; empty otherwise.
  std::vector<int> sim_object_ids;
};

// The driver's frame (depth in metres) with the camera's intrinsics as
// core/perception takes it.
perception::DepthFrame ToPerceptionFrame(const client::DepthFrame& frame,
                                         const CameraIntrinsics& intrinsics);

// Runs the perception pipeline (select_target is ignored: every cluster
// becomes an object). Errors: Perceive's and the normal estimation's.
absl::StatusOr<Observation> Observe(const client::DepthFrame& frame,
                                    const CameraIntrinsics& intrinsics,
                                    const panda::LinkCollisionModel& links,
                                    perception::PerceptionOptions options);

// SIMULATION ONLY, the given-grasps protocol: the same pipeline (robot
// removal, workspace crop, table plane, shape completion), but the objects
// are the simulator's segmentation masks (frame.image.segment with its
// labels) instead of perception's clusters: an object is the kept points
// its mask covers, when there are at least options.clusters.min_points of
// them; kept points under the table's mask are the table, the others
// background or table as perception labelled them. Sets
// sim_object_ids. InvalidArgument for a frame without segments; Observe's
// errors.
absl::StatusOr<Observation> ObserveWithMasks(const client::DepthFrame& frame,
                                             const CameraIntrinsics& intrinsics,
                                             const panda::LinkCollisionModel& links,
                                             perception::PerceptionOptions options);

}  // namespace scn::planner
