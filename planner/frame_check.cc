#include "planner/frame_check.h"

#include <cmath>
#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace scn::planner {

absl::Status ValidateJointState(const client::RobotJointState& state,
                                const client::RobotInfo& info, const FrameCheckOptions& options) {
  const double slack = options.joint_limit_slack_rad;
  for (int j = 0; j < panda::kNumJoints; ++j) {
    const double q = state.q[j];
    if (!std::isfinite(q) || !std::isfinite(state.dq[j])) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "joint state refused: joint %d position %g, velocity %g is not finite", j + 1, q,
          state.dq[j]));
    }
    if (q < info.lower[j] - slack || q > info.upper[j] + slack) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "joint state refused: joint %d at %.4f rad is outside its limits [%.4f, %.4f]", j + 1,
          q, info.lower[j], info.upper[j]));
    }
  }
  const double w = state.finger_width;
  if (!std::isfinite(w) || w < 0 || w > info.gripper_max_width + slack) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "joint state refused: finger width %g m is outside [0, %g]", w, info.gripper_max_width));
  }
  return absl::OkStatus();
}

absl::Status ValidateDepthFrame(const client::DepthFrame& frame,
                                const client::RobotCameraInfo& camera,
                                const client::RobotInfo& info, const FrameCheckOptions& options) {
  const DepthImage& image = frame.image;
  if (image.width != camera.intrinsics.width || image.height != camera.intrinsics.height) {
    return absl::DataLossError(absl::StrFormat(
        "depth frame refused: %d x %d pixels, the camera's are %d x %d", image.width,
        image.height, camera.intrinsics.width, camera.intrinsics.height));
  }
  const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  if (image.depth.size() != n) {
    return absl::DataLossError(absl::StrFormat(
        "depth frame refused: %zu depth values for %d x %d pixels", image.depth.size(),
        image.width, image.height));
  }
  size_t corrupt = 0, valid = 0, first_corrupt = 0;
  for (size_t i = 0; i < n; ++i) {
    const float z = image.depth[i];
    if (!std::isfinite(z) || z < 0) {
      if (corrupt++ == 0) first_corrupt = i;
    } else if (z > 0) {
      ++valid;
    }
  }
  if (corrupt > 0) {
    return absl::DataLossError(absl::StrFormat(
        "depth frame refused: %zu pixels with non-finite or negative depth (first: pixel (%zu, "
        "%zu) = %g)",
        corrupt, first_corrupt % image.width, first_corrupt / image.width,
        image.depth[first_corrupt]));
  }
  if (static_cast<double>(valid) < options.min_valid_fraction * static_cast<double>(n)) {
    return absl::DataLossError(absl::StrFormat(
        "depth frame refused: %zu of %zu pixels have depth (under %.0f%%): the camera sees "
        "nothing",
        valid, n, 100 * options.min_valid_fraction));
  }
  if (!frame.X_BC.matrix().allFinite())
    return absl::DataLossError("depth frame refused: the camera pose X_BC is not finite");
  if (absl::Status s = ValidateJointState(frame.state, info, options); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("depth frame's ", s.message()));
  }
  return absl::OkStatus();
}

}  // namespace scn::planner
