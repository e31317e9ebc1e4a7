// Fusion of several depth views into one surface: a dense truncated signed
// distance volume (TSDF, after KinectFusion) over a bounded box in the robot
// base frame B, and the surface it holds as points with normals.
//
// Each voxel keeps the weighted mean of the projective signed distance
// (depth at the voxel's pixel minus the voxel's depth along the camera z),
// truncated to [-truncation_m, truncation_m] and stored divided by it, so in
// [-1, 1]: > 0 in front of the surface (seen free), < 0 just behind it.
// Voxels further behind than the truncation are left alone (occluded, not
// known), and a view's weight behind the surface drops linearly from one
// voxel deep to zero at the truncation, so that at an edge one view's back
// band does not outvote another view's free space. The surface is the zero crossings along the
// voxel edges between two observed voxels, placed by linear interpolation; its normal is the TSDF's
// gradient (central differences), which points out of the object toward the free space some view
// saw.
//
// Why our own and dense (docs/perception.md has the measurements): the
// planner fuses over one target's box (a few hundred thousand voxels, a few
// milliseconds a view), which needs no hashing; Open3D's
// ScalableTSDFVolume gives the same surface but costs a heavy dependency
// and compile time, and PCL has no TSDF in the packaged release.
//
// Frames: everything in B; cameras as core/world/camera.h (OpenCV, depth
// along z in metres, 0 = no return). Thread-compatible: one volume per
// thread, const methods safe together.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/robot_filter.h"
#include "core/robot/link_geometry.h"

namespace scn::perception {

struct TsdfOptions {
  Aabb box_B;                   // the volume, axis-aligned in B (m); must have positive extent
  double voxel_size_m = 0.003;  // edge of one voxel
  // Band (m) each side of a measured surface that a view updates; about
  // four voxels, wider than the depth noise at 1-2 m (a few mm).
  double truncation_m = 0.012;
  double min_depth_m = 0.1;  // depths outside the range update nothing
  double max_depth_m = 3.0;
  int64_t max_voxels = 16'000'000;  // ResourceExhausted beyond (12 bytes a voxel)
};

// The fused surface: n x 3 rows each, in B.
struct FusedSurface {
  PointCloud points_B;
  PointCloud normals_B;  // unit, outward (toward the free space a view saw)
  // How many views measured each point (saw it within the truncation band).
  std::vector<uint8_t> num_views;
};

struct IntegrationStats {
  int64_t pixels_used = 0;    // valid depth, not masked
  int64_t pixels_masked = 0;  // skipped by the caller's mask (the robot)
  int64_t voxels_updated = 0;
  double seconds = 0;
};

class TsdfVolume {
 public:
  // InvalidArgument for a box without positive finite extent, a voxel size
  // or truncation not finite and > 0, a truncation under one voxel, or a
  // bad depth range; ResourceExhausted for more voxels than max_voxels.
  static absl::StatusOr<TsdfVolume> Create(const TsdfOptions& options);

  // Integrates one view: frame's depth (metres, or raw with its scale)
  // seen from frame.X_BC with frame.intrinsics. `skip_pixel`, when not
  // empty, holds width x height flags (row-major); a nonzero pixel updates
  // nothing (the robot's own pixels: see IntegrateWithoutRobot). Errors,
  // with the volume unchanged: ValidateFrame's (NaN or negative depth, zero
  // or non-finite intrinsics, a non-orthonormal X_BC, ...), InvalidArgument
  // for a mask of the wrong size, ResourceExhausted after 32 views.
  absl::StatusOr<IntegrationStats> Integrate(const DepthFrame& frame,
                                             const std::vector<uint8_t>& skip_pixel = {});

  // The zero-crossing surface. FailedPrecondition when no view was
  // integrated (an empty volume); an integrated volume that holds no
  // surface gives an empty result.
  absl::StatusOr<FusedSurface> ExtractSurface() const;

  // The voxel holding p_B: false when outside the box or never observed;
  // else true with its TSDF (in [-1, 1], units of the truncation).
  bool Observed(const Vec3& p_B, double* tsdf = nullptr) const;

  int num_views() const { return num_views_; }
  const TsdfOptions& options() const { return options_; }
  int64_t num_voxels() const { return int64_t(tsdf_.size()); }

 private:
  TsdfVolume() = default;
  int64_t Index(int x, int y, int z) const { return (int64_t(z) * ny_ + y) * nx_ + x; }
  Vec3 VoxelCenter_B(int x, int y, int z) const;
  // Central-difference gradient of the TSDF at voxel (x, y, z), one-sided
  // where a neighbour is unobserved; false when neither side is.
  bool Gradient(int x, int y, int z, Vec3* g) const;

  TsdfOptions options_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> tsdf_;        // per voxel, in [-1, 1]
  std::vector<float> weight_;      // per voxel, 0 = never observed
  std::vector<uint32_t> seen_by_;  // per voxel, bit v: view v measured it within the band
  int num_views_ = 0;
};

// The robot's own pixels of `frame`: 1 where the pixel's point lies within
// the filter's margin of a link at the frame's joint state (robot_filter.h),
// 0 elsewhere; width x height, row-major. Errors: DepthToCloud's and
// RemoveRobot's.
absl::StatusOr<std::vector<uint8_t>> RobotPixelMask(const DepthFrame& frame,
                                                    const panda::LinkCollisionModel& model,
                                                    const RobotFilterOptions& options = {});

// Integrates `frame` with its robot pixels masked out: the arm and the
// hand never enter the volume, in any view. Errors: RobotPixelMask's and
// Integrate's (the volume unchanged).
absl::StatusOr<IntegrationStats> IntegrateWithoutRobot(const DepthFrame& frame,
                                                       const panda::LinkCollisionModel& model,
                                                       const RobotFilterOptions& options,
                                                       TsdfVolume* volume);

}  // namespace scn::perception
