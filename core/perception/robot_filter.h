// Stage 2: removes the robot's own links from a cloud by geometry. Every
// point within `margin_m` of a link at the frame's joint state is dropped;
// segmentation labels are never used (a real camera has none).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"

namespace scn::perception {

struct RobotFilterOptions {
  // Distance (m) from a link's surface within which a point is the robot.
  // 1.5 cm covers depth noise of a few millimetres at 1-2 m, calibration
  // error of X_BC of about a centimetre, and the built-in capsules' own fit
  // (every mesh vertex within 1 mm of the union); larger margins eat table
  // and object points next to the gripper.
  double margin_m = 0.015;
};

struct RobotFilterResult {
  PointCloud kept_B;                // the input's rows that are not the robot
  std::vector<int32_t> kept_index;  // their rows in the input
  std::vector<int32_t> removed_index;
  // Removed points per link (panda::Link order), each counted once, on the
  // first link (in that order) that claims it.
  std::array<int64_t, panda::kNumLinks> removed_per_link{};
  int64_t num_input = 0;
  int64_t num_removed() const { return int64_t(removed_index.size()); }
};

// cloud_B: n x 3 in the robot base frame B. q (rad) and finger_opening_m (m)
// place the links by forward kinematics; `model`'s shapes decide the
// distance: a link with primitives (the built-in capsules and finger boxes)
// uses their signed distance (so points inside count too); a mesh link uses
// the unsigned distance to its triangles (a camera sees surfaces, so no
// point lies deep inside a link). Errors: InvalidArgument for a non-finite
// q, opening or margin, a negative margin, or a non-finite point.
absl::StatusOr<RobotFilterResult> RemoveRobot(const PointCloud& cloud_B,
                                              const panda::JointVector& q, double finger_opening_m,
                                              const panda::LinkCollisionModel& model,
                                              const RobotFilterOptions& options = {});

// The links' poses in B at (q, opening), panda::Link order (link0 = identity).
std::array<Pose, panda::kNumLinks> LinkPoses(const panda::JointVector& q, double finger_opening_m);

}  // namespace scn::perception
