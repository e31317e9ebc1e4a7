#include "core/perception/tsdf_fusion.h"

#include <algorithm>
#include <bitset>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::perception {
namespace {

constexpr int kMaxViews = 32;  // one bit each in seen_by_
// A real crossing changes the TSDF by about voxel / truncation (/ cos of
// the view angle) from one voxel to the next; a step this large is the
// border between seen-free space and another view's back band, not a surface.
constexpr float kMaxCrossingStep = 1.0f;

}  // namespace

absl::StatusOr<TsdfVolume> TsdfVolume::Create(const TsdfOptions& o) {
  const Vec3 extent = o.box_B.extent();
  if (!o.box_B.min.allFinite() || !o.box_B.max.allFinite() || !(extent.minCoeff() > 0)) {
    return absl::InvalidArgumentError("TsdfVolume: box_B must have positive finite extent");
  }
  if (!std::isfinite(o.voxel_size_m) || !(o.voxel_size_m > 0) || !std::isfinite(o.truncation_m) ||
      !(o.truncation_m >= o.voxel_size_m)) {
    return absl::InvalidArgumentError(
        "TsdfVolume: voxel_size_m must be finite and > 0, truncation_m finite and >= one voxel");
  }
  if (!(o.min_depth_m >= 0) || !(o.max_depth_m > o.min_depth_m) || !std::isfinite(o.max_depth_m)) {
    return absl::InvalidArgumentError("TsdfVolume: need 0 <= min_depth_m < max_depth_m, finite");
  }
  const Vec3 n = (extent / o.voxel_size_m).array().ceil();
  const double total = n.x() * n.y() * n.z();
  if (!(total <= double(o.max_voxels))) {
    return absl::ResourceExhaustedError(
        absl::StrCat("TsdfVolume: ", total, " voxels, more than max_voxels ", o.max_voxels));
  }
  TsdfVolume v;
  v.options_ = o;
  v.nx_ = int(n.x());
  v.ny_ = int(n.y());
  v.nz_ = int(n.z());
  const size_t size = size_t(total);
  v.tsdf_.assign(size, 1.0f);
  v.weight_.assign(size, 0.0f);
  v.seen_by_.assign(size, 0u);
  return v;
}

Vec3 TsdfVolume::VoxelCenter_B(int x, int y, int z) const {
  return options_.box_B.min + options_.voxel_size_m * Vec3(x + 0.5, y + 0.5, z + 0.5);
}

absl::StatusOr<IntegrationStats> TsdfVolume::Integrate(const DepthFrame& frame,
                                                       const std::vector<uint8_t>& skip_pixel) {
  const auto t0 = std::chrono::steady_clock::now();
  SCN_RETURN_IF_ERROR(ValidateFrame(frame));
  const CameraIntrinsics& k = frame.intrinsics;
  const size_t pixels = size_t(k.width) * size_t(k.height);
  if (!skip_pixel.empty() && skip_pixel.size() != pixels) {
    return absl::InvalidArgumentError(absl::StrCat("TsdfVolume::Integrate: skip_pixel has ",
                                                   skip_pixel.size(), " flags for ", pixels,
                                                   " pixels"));
  }
  if (num_views_ >= kMaxViews) {
    return absl::ResourceExhaustedError("TsdfVolume::Integrate: 32 views at most");
  }
  // Depth in metres, 0 where there is no return, outside the range, or masked.
  IntegrationStats stats;
  std::vector<float> depth(pixels, 0.0f);
  for (size_t p = 0; p < pixels; ++p) {
    const double d = PixelDepth_m(frame, p);
    if (!(d >= options_.min_depth_m && d <= options_.max_depth_m)) continue;
    if (!skip_pixel.empty() && skip_pixel[p] != 0) {
      ++stats.pixels_masked;
      continue;
    }
    depth[p] = float(d);
    ++stats.pixels_used;
  }

  const Pose X_CB = frame.X_BC.inverse();
  const Eigen::Matrix3d R = X_CB.linear();
  const Vec3 step_x = R.col(0) * options_.voxel_size_m;
  const double trunc = options_.truncation_m;
  const double dropoff_m = options_.voxel_size_m;
  const uint32_t bit = 1u << num_views_;
  for (int z = 0; z < nz_; ++z) {
    for (int y = 0; y < ny_; ++y) {
      // The voxel centres of one row in C, one step of the box's x axis apart.
      Vec3 p_C = X_CB * VoxelCenter_B(0, y, z);
      for (int x = 0; x < nx_; ++x, p_C += step_x) {
        const int64_t pixel = NearestPixel(k, p_C, options_.min_depth_m);
        if (pixel < 0) continue;
        const float d = depth[size_t(pixel)];
        if (d <= 0) continue;
        const double sdf = d - p_C.z();
        if (sdf < -trunc) continue;  // occluded by the surface: unknown
        const float value = float(std::min(1.0, sdf / trunc));
        // Behind the surface a view's word weakens to nothing at the
        // truncation (Voxblox's drop-off): at an edge one view's back band
        // overlaps another's free space, and equal weights would grow the
        // edge outward by a good part of the truncation.
        const float dw = sdf >= -dropoff_m ? 1.0f : float((trunc + sdf) / (trunc - dropoff_m));
        const int64_t i = Index(x, y, z);
        const float w = weight_[size_t(i)];
        if (dw <= 0) continue;
        tsdf_[size_t(i)] = (tsdf_[size_t(i)] * w + value * dw) / (w + dw);
        weight_[size_t(i)] = w + dw;
        if (sdf < trunc) seen_by_[size_t(i)] |= bit;
        ++stats.voxels_updated;
      }
    }
  }
  ++num_views_;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

bool TsdfVolume::Gradient(int x, int y, int z, Vec3* g) const {
  const int c[3] = {x, y, z};
  const int n[3] = {nx_, ny_, nz_};
  const float centre = tsdf_[size_t(Index(x, y, z))];
  for (int a = 0; a < 3; ++a) {
    int lo[3] = {x, y, z}, hi[3] = {x, y, z};
    --lo[a];
    ++hi[a];
    const bool has_lo = c[a] > 0 && weight_[size_t(Index(lo[0], lo[1], lo[2]))] > 0;
    const bool has_hi = c[a] + 1 < n[a] && weight_[size_t(Index(hi[0], hi[1], hi[2]))] > 0;
    const float v_lo = has_lo ? tsdf_[size_t(Index(lo[0], lo[1], lo[2]))] : centre;
    const float v_hi = has_hi ? tsdf_[size_t(Index(hi[0], hi[1], hi[2]))] : centre;
    if (!has_lo && !has_hi) return false;
    (*g)[a] = (v_hi - v_lo) / ((has_lo && has_hi) ? 2.0 : 1.0);
  }
  return true;
}

absl::StatusOr<FusedSurface> TsdfVolume::ExtractSurface() const {
  if (num_views_ == 0) {
    return absl::FailedPreconditionError("TsdfVolume::ExtractSurface: no view integrated");
  }
  std::vector<float> points, normals;
  std::vector<uint8_t> views;
  for (int z = 0; z < nz_; ++z) {
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        const int64_t i = Index(x, y, z);
        if (weight_[size_t(i)] <= 0) continue;
        const float t0 = tsdf_[size_t(i)];
        const int nb[3][3] = {{x + 1, y, z}, {x, y + 1, z}, {x, y, z + 1}};
        for (const auto& b : nb) {
          if (b[0] >= nx_ || b[1] >= ny_ || b[2] >= nz_) continue;
          const int64_t j = Index(b[0], b[1], b[2]);
          if (weight_[size_t(j)] <= 0) continue;
          const float t1 = tsdf_[size_t(j)];
          if ((t0 > 0) == (t1 > 0) || std::abs(t0 - t1) > kMaxCrossingStep) continue;
          const double f = t0 / double(t0 - t1);  // in [0, 1]
          Vec3 g0, g1;
          if (!Gradient(x, y, z, &g0) || !Gradient(b[0], b[1], b[2], &g1)) continue;
          const Vec3 g = (1 - f) * g0 + f * g1;
          if (!(g.norm() > 1e-9)) continue;
          const Vec3 p = (1 - f) * VoxelCenter_B(x, y, z) + f * VoxelCenter_B(b[0], b[1], b[2]);
          const Vec3 nrm = g.normalized();
          for (int a = 0; a < 3; ++a) {
            points.push_back(float(p[a]));
            normals.push_back(float(nrm[a]));
          }
          views.push_back(
              uint8_t(std::bitset<32>(seen_by_[size_t(i)] | seen_by_[size_t(j)]).count()));
        }
      }
    }
  }
  FusedSurface out;
  const int64_t n = int64_t(views.size());
  out.points_B = Eigen::Map<const PointCloud>(points.data(), n, 3);
  out.normals_B = Eigen::Map<const PointCloud>(normals.data(), n, 3);
  out.num_views = std::move(views);
  return out;
}

bool TsdfVolume::Observed(const Vec3& p_B, double* tsdf) const {
  if (!p_B.allFinite()) return false;
  const Vec3 g = (p_B - options_.box_B.min) / options_.voxel_size_m;
  const Eigen::Vector3i c = g.array().floor().cast<int>();
  if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= nx_ || c.y() >= ny_ || c.z() >= nz_)
    return false;
  const int64_t i = Index(c.x(), c.y(), c.z());
  if (weight_[size_t(i)] <= 0) return false;
  if (tsdf != nullptr) *tsdf = tsdf_[size_t(i)];
  return true;
}

absl::StatusOr<std::vector<uint8_t>> RobotPixelMask(const DepthFrame& frame,
                                                    const panda::LinkCollisionModel& model,
                                                    const RobotFilterOptions& options) {
  SCN_ASSIGN_OR_RETURN(DepthToCloudResult cloud, DepthToCloud(frame));
  SCN_ASSIGN_OR_RETURN(RobotFilterResult robot,
                       RemoveRobot(cloud.cloud_B, frame.q, frame.finger_opening_m, model, options));
  std::vector<uint8_t> mask(size_t(frame.intrinsics.width) * size_t(frame.intrinsics.height), 0);
  for (int32_t r : robot.removed_index) mask[size_t(cloud.pixel_index[size_t(r)])] = 1;
  return mask;
}

absl::StatusOr<IntegrationStats> IntegrateWithoutRobot(const DepthFrame& frame,
                                                       const panda::LinkCollisionModel& model,
                                                       const RobotFilterOptions& options,
                                                       TsdfVolume* volume) {
  if (volume == nullptr) return absl::InvalidArgumentError("IntegrateWithoutRobot: no volume");
  SCN_ASSIGN_OR_RETURN(std::vector<uint8_t> mask, RobotPixelMask(frame, model, options));
  return volume->Integrate(frame, mask);
}

}  // namespace scn::perception
