// Perception input and stage 1: a depth image from a camera whose pose in the
// robot base frame B is known -> a point cloud in B.
//
// Camera conventions are core/world/camera.h's: frame C is OpenCV's (x right,
// y down, z forward), depth is the z coordinate in C in metres, 0 means no
// return, pixel centres sit at integer (u, v).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"
#include "core/world/camera.h"

namespace scn::perception {

// One depth frame as a driver delivers it. Exactly one of depth_m and
// depth_raw holds the image: width x height values, row-major, top row first.
struct DepthFrame {
  CameraIntrinsics intrinsics;   // pixels; intrinsics.width x height is the image size
  std::vector<float> depth_m;    // metres along camera z; 0 = no return
  std::vector<uint16_t> depth_raw;  // or raw sensor units; 0 = no return
  double depth_scale_m = 0.001;     // metres per raw unit (depth_raw only)
  Pose X_BC = Pose::Identity();     // camera pose in the robot base frame B
  // The joint state stamped on the image (rad) and the finger opening (m,
  // total between the fingers): where the robot's links were when it was taken.
  panda::JointVector q = panda::JointVector::Zero();
  double finger_opening_m = 0.0;
};

// InvalidArgument (naming the field) for: a non-positive or too large image
// size, non-finite or non-positive focal lengths, non-finite principal point,
// no image or both images, an image whose size is not width x height, a NaN,
// infinite or negative depth (no return is 0), a bad depth scale, an X_BC
// whose rotation is not a rotation or whose translation is not finite, a
// non-finite q or opening.
absl::Status ValidateFrame(const DepthFrame& frame);

// The depth (m) of pixel i (row-major) of a valid frame, from depth_m or
// depth_raw; 0 is no return.
inline double PixelDepth_m(const DepthFrame& frame, size_t i) {
  return frame.depth_m.empty() ? frame.depth_raw[i] * frame.depth_scale_m
                               : double(frame.depth_m[i]);
}

// The row-major index of the pixel nearest the projection of p_C (camera
// frame C, OpenCV's: pixel centres at integer (u, v)); -1 when p_C lies
// less than min_z in front of the camera or projects outside the image.
inline int64_t NearestPixel(const CameraIntrinsics& k, const Vec3& p_C, double min_z) {
  if (!(p_C.z() >= min_z)) return -1;
  const long u = std::lround(k.fx * p_C.x() / p_C.z() + k.cx);
  const long v = std::lround(k.fy * p_C.y() / p_C.z() + k.cy);
  if (u < 0 || v < 0 || u >= k.width || v >= k.height) return -1;
  return int64_t(v) * k.width + u;
}

struct DepthToCloudOptions {
  // Depths outside [min_depth_m, max_depth_m] are dropped as unreliable
  // (counted in num_out_of_range).
  double min_depth_m = 0.1;
  double max_depth_m = 5.0;
};

struct DepthToCloudResult {
  PointCloud cloud_B;               // n x 3, metres, robot base frame
  std::vector<int32_t> pixel_index;  // row-major pixel (v * width + u) of each row
  int64_t num_pixels = 0;
  int64_t num_no_return = 0;     // depth 0
  int64_t num_out_of_range = 0;  // outside the options' depth range
  int64_t num_points() const { return cloud_B.rows(); }
};

// Deprojects every valid pixel (core/world/camera.h's Deproject with the
// camera at X_BC), rows in row-major pixel order. Errors: ValidateFrame's,
// and InvalidArgument for a bad depth range.
absl::StatusOr<DepthToCloudResult> DepthToCloud(const DepthFrame& frame,
                                                const DepthToCloudOptions& options = {});

// Rows `index` of `cloud`, in that order (indices must be in range).
PointCloud SelectRows(const PointCloud& cloud, const std::vector<int32_t>& index);

}  // namespace scn::perception
