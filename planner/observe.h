// What the planner process sees: a depth frame from the robot driver turned
// into core/planning's Perception by core/perception (the robot removed by
// its link geometry at the joint state stamped on the frame; no simulator
// labels or ground truth are read).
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

}  // namespace scn::planner
