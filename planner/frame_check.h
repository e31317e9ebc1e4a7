// What the planner accepts from a robot driver before it plans on it: a
// joint state inside the arm's limits and a depth frame of the camera's
// size with finite, non-negative depth and enough valid pixels. A driver
// fault (a broken cable, a camera dropping frames, a firmware bug) must end
// in a clear error and no motion, never in a plan over garbage: perception
// would drop NaN pixels silently or plan on an empty table.
//
// Units: radians, metres. Depth 0 means "no return" (as a real depth camera
// reports it); negative or non-finite depth is corrupt.
#pragma once

#include "absl/status/status.h"
#include "client/robot_driver.h"

namespace scn::planner {

struct FrameCheckOptions {
  // A measured joint may sit this far past its limit (encoder noise at a
  // limit; libfranka's joint limits have the same slack).
  double joint_limit_slack_rad = 0.005;
  // Fraction of pixels with depth > 0 below which a frame is refused: an
  // all-zero frame is a camera that sees nothing, not an empty table.
  double min_valid_fraction = 0.05;
};

// FailedPrecondition naming the joint, its value and its limits when q
// (or dq) is not finite, q lies outside [lower - slack, upper + slack] of
// `info`, or the finger width is outside [0, gripper_max_width + slack].
absl::Status ValidateJointState(const client::RobotJointState& state,
                                const client::RobotInfo& info,
                                const FrameCheckOptions& options = {});

// DataLoss naming what is wrong: a size other than the camera's, a pixel
// count other than width * height, non-finite or negative depth (the count
// and the first pixel), fewer valid pixels than min_valid_fraction, a
// non-finite camera pose; then the frame's joint state as above.
absl::Status ValidateDepthFrame(const client::DepthFrame& frame,
                                const client::RobotCameraInfo& camera,
                                const client::RobotInfo& info,
                                const FrameCheckOptions& options = {});

}  // namespace scn::planner
