#include "core/perception/depth_to_cloud.h"

#include <cmath>
#include <string>

#include "absl/strings/str_format.h"
#include "core/geometry/pose.h"

namespace scn::perception {
namespace {

// Larger images than any depth sensor gives are a caller error, and the cap
// keeps width * height far from int32 overflow in pixel indices.
constexpr int kMaxImageSide = 16384;

bool Finite(double x) { return std::isfinite(x); }

}  // namespace

absl::Status ValidateFrame(const DepthFrame& frame) {
  const CameraIntrinsics& k = frame.intrinsics;
  if (k.width <= 0 || k.height <= 0 || k.width > kMaxImageSide || k.height > kMaxImageSide) {
    return absl::InvalidArgumentError(
        absl::StrFormat("DepthFrame: image size %d x %d outside [1, %d]", k.width, k.height,
                        kMaxImageSide));
  }
  if (!Finite(k.fx) || !Finite(k.fy) || k.fx <= 0 || k.fy <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("DepthFrame: focal lengths fx=%g fy=%g must be finite and > 0", k.fx, k.fy));
  }
  if (!Finite(k.cx) || !Finite(k.cy)) {
    return absl::InvalidArgumentError("DepthFrame: principal point cx, cy must be finite");
  }
  const bool has_m = !frame.depth_m.empty(), has_raw = !frame.depth_raw.empty();
  if (!has_m && !has_raw) return absl::InvalidArgumentError("DepthFrame: empty depth image");
  if (has_m && has_raw) {
    return absl::InvalidArgumentError("DepthFrame: both depth_m and depth_raw are set; give one");
  }
  const size_t n = size_t(k.width) * size_t(k.height);
  const size_t got = has_m ? frame.depth_m.size() : frame.depth_raw.size();
  if (got != n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "DepthFrame: depth image has %d values, intrinsics say %d x %d = %d", got, k.width,
        k.height, n));
  }
  if (has_m) {
    for (size_t i = 0; i < n; ++i) {
      const float z = frame.depth_m[i];
      if (!std::isfinite(z) || z < 0.0f) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "DepthFrame: depth %g at pixel (u=%d, v=%d) is not a finite value >= 0 "
            "(no return is 0)",
            z, int(i % k.width), int(i / k.width)));
      }
    }
  } else if (!Finite(frame.depth_scale_m) || frame.depth_scale_m <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("DepthFrame: depth_scale_m %g must be finite and > 0", frame.depth_scale_m));
  }
  if (!frame.X_BC.translation().allFinite()) {
    return absl::InvalidArgumentError("DepthFrame: X_BC translation is not finite");
  }
  if (absl::Status st = ValidateRotation(frame.X_BC.linear()); !st.ok()) {
    return absl::InvalidArgumentError("DepthFrame: X_BC: " + std::string(st.message()));
  }
  if (!frame.q.allFinite()) return absl::InvalidArgumentError("DepthFrame: q is not finite");
  if (!Finite(frame.finger_opening_m)) {
    return absl::InvalidArgumentError("DepthFrame: finger_opening_m is not finite");
  }
  return absl::OkStatus();
}

absl::StatusOr<DepthToCloudResult> DepthToCloud(const DepthFrame& frame,
                                                const DepthToCloudOptions& options) {
  if (absl::Status st = ValidateFrame(frame); !st.ok()) return st;
  if (!Finite(options.min_depth_m) || !Finite(options.max_depth_m) || options.min_depth_m < 0 ||
      options.max_depth_m <= options.min_depth_m) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "DepthToCloud: depth range [%g, %g] m must be finite with 0 <= min < max",
        options.min_depth_m, options.max_depth_m));
  }
  const CameraIntrinsics& k = frame.intrinsics;
  DepthToCloudResult result;
  result.num_pixels = int64_t(k.width) * k.height;

  // The range filter writes 0 (no return) so that Deproject, which keeps
  // every pixel with depth > 0 in row-major order, sees only valid pixels.
  DepthImage image;
  image.width = k.width;
  image.height = k.height;
  image.depth.resize(size_t(result.num_pixels));
  const float lo = float(options.min_depth_m), hi = float(options.max_depth_m);
  result.pixel_index.reserve(size_t(result.num_pixels));
  for (int64_t i = 0; i < result.num_pixels; ++i) {
    float z = float(PixelDepth_m(frame, size_t(i)));
    if (z == 0.0f) {
      ++result.num_no_return;
    } else if (z < lo || z > hi) {
      ++result.num_out_of_range;
      z = 0.0f;
    } else {
      result.pixel_index.push_back(int32_t(i));
    }
    image.depth[i] = z;
  }
  Camera camera;
  camera.intrinsics = k;
  camera.X_WC = frame.X_BC;  // "world" = B here
  result.cloud_B = Deproject(image, camera);
  return result;
}

PointCloud SelectRows(const PointCloud& cloud, const std::vector<int32_t>& index) {
  PointCloud out(int64_t(index.size()), 3);
  for (size_t i = 0; i < index.size(); ++i) out.row(int64_t(i)) = cloud.row(index[i]);
  return out;
}

}  // namespace scn::perception
