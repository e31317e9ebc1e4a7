#include "core/world/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/geometry/pose.h"

namespace scn {

Camera MakeCamera(double azimuth, double elevation, double distance, const Vec3& target_W) {
  // Direction from the target to the eye: (-1, 0, 0) tilted up by `elevation`,
  // then turned about world z by `azimuth` (counter-clockwise seen from above).
  const double ce = std::cos(elevation);
  const Vec3 dir_W(-ce * std::cos(azimuth), -ce * std::sin(azimuth), std::sin(elevation));
  Camera camera;
  camera.X_WC = LookAt(target_W + distance * dir_W, target_W, Vec3::UnitZ());
  return camera;
}

Camera SampleCamera(Rng& rng, const Vec3& target_W, const CameraPoseRange& range) {
  // Draw order (azimuth, elevation, distance) is part of the data format:
  // changing it changes every generated shard for a given seed.
  const double azimuth = rng.Uniform(range.azimuth_min, range.azimuth_max);
  const double elevation = rng.Uniform(range.elevation_min, range.elevation_max);
  const double distance = rng.Uniform(range.distance_min, range.distance_max);
  return MakeCamera(azimuth, elevation, distance, target_W);
}

namespace {

// Edge pixels of the clean image: valid, with an empty 4-neighbour or one
// whose depth differs by more than `jump` * z (the image border is no edge).
std::vector<uint8_t> DepthEdges(const DepthImage& image, double jump) {
  const int w = image.width, h = image.height;
  std::vector<uint8_t> edge(image.depth.size(), 0);
  if (w <= 0 || h <= 0 || image.depth.size() < size_t(w) * h) return edge;
  auto valid = [&](float z) { return z > 0.0f && std::isfinite(z); };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = size_t(v) * w + u;
      const float z = image.depth[i];
      if (!valid(z)) continue;
      const double limit = jump * z;
      auto differs = [&](int uu, int vv) {
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) return false;
        const float zn = image.depth[size_t(vv) * w + uu];
        return !valid(zn) || std::abs(double(zn) - z) > limit;
      };
      edge[i] = differs(u - 1, v) || differs(u + 1, v) || differs(u, v - 1) || differs(u, v + 1);
    }
  }
  return edge;
}

}  // namespace

void AddDepthNoise(DepthImage* image, const DepthNoiseOptions& options, Rng& rng) {
  if (image == nullptr) return;
  const double dropout = std::clamp(options.dropout, 0.0, 1.0);
  const double edge_dropout = std::clamp(options.edge_dropout, 0.0, 1.0);
  const bool has_segments = image->segment.size() == image->depth.size();
  std::vector<uint8_t> edge;
  if (edge_dropout > 0.0) edge = DepthEdges(*image, options.edge_jump);
  // Row-major over valid pixels: one uniform for dropout, one for an edge
  // pixel's dropout, then (if kept) one normal. Invalid pixels consume
  // nothing, so the stream depends on the image.
  for (size_t i = 0; i < image->depth.size(); ++i) {
    float& z = image->depth[i];
    if (!(z > 0.0f) || !std::isfinite(z)) continue;
    bool drop = rng.Uniform() < dropout;
    if (!drop && !edge.empty() && edge[i]) drop = rng.Uniform() < edge_dropout;
    if (!drop) {
      const double zd = z;
      const double sigma = std::max(0.0, options.sigma_base + options.sigma_quadratic * zd * zd);
      const double noisy = zd + sigma * rng.Normal();
      if (noisy > 0.0) {
        z = static_cast<float>(noisy);
      } else {
        drop = true;
      }
    }
    if (drop) {
      z = 0.0f;
      if (has_segments) image->segment[i] = -1;
    }
  }
}

PointCloud Deproject(const DepthImage& image, const Camera& camera, int segment_id) {
  const size_t n_pixels = size_t(std::max(0, image.width)) * size_t(std::max(0, image.height));
  if (image.depth.size() < n_pixels) return PointCloud(0, 3);
  const bool filter = segment_id >= 0;
  if (filter && image.segment.size() < n_pixels) return PointCloud(0, 3);

  auto keep = [&](size_t i) {
    const float z = image.depth[i];
    if (!(z > 0.0f) || !std::isfinite(z)) return false;
    return !filter || image.segment[i] == segment_id;
  };
  int64_t count = 0;
  for (size_t i = 0; i < n_pixels; ++i) count += keep(i) ? 1 : 0;

  const CameraIntrinsics& k = camera.intrinsics;
  const Mat3 R_WC = camera.X_WC.linear();
  const Vec3 p_WCo = camera.X_WC.translation();
  const double inv_fx = 1.0 / k.fx, inv_fy = 1.0 / k.fy;
  PointCloud cloud_W(count, 3);
  int64_t row = 0;
  for (int v = 0; v < image.height; ++v) {
    const double y_over_z = (v - k.cy) * inv_fy;
    for (int u = 0; u < image.width; ++u) {
      const size_t i = size_t(v) * image.width + u;
      if (!keep(i)) continue;
      const double z = image.depth[i];
      const Vec3 p_C((u - k.cx) * inv_fx * z, y_over_z * z, z);
      cloud_W.row(row++) = (R_WC * p_C + p_WCo).cast<float>().transpose();
    }
  }
  return cloud_W;
}

Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Project(const PointCloud& cloud_W,
                                                                  const Camera& camera) {
  const CameraIntrinsics& k = camera.intrinsics;
  const Pose X_CW = camera.X_WC.inverse();
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> uvz(cloud_W.rows(), 3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int64_t i = 0; i < cloud_W.rows(); ++i) {
    const Vec3 p_C = X_CW * cloud_W.row(i).transpose().cast<double>();
    const double z = p_C.z();
    if (z > 0.0) {
      uvz.row(i) << k.fx * p_C.x() / z + k.cx, k.fy * p_C.y() / z + k.cy, z;
    } else {
      uvz.row(i) << nan, nan, z;  // behind (or on) the image plane: no pixel
    }
  }
  return uvz;
}

RgbImage DepthToImage(const DepthImage& image) {
  const int w = std::max(0, image.width), h = std::max(0, image.height);
  RgbImage out(w, h, 0);
  const size_t n = size_t(w) * h;
  if (image.depth.size() < n) return out;
  float near = std::numeric_limits<float>::infinity(), far = 0.0f;
  for (size_t i = 0; i < n; ++i) {
    const float z = image.depth[i];
    if (z > 0.0f && std::isfinite(z)) {
      near = std::min(near, z);
      far = std::max(far, z);
    }
  }
  const double span = far > near ? double(far) - near : 1.0;
  for (size_t i = 0; i < n; ++i) {
    const float z = image.depth[i];
    if (!(z > 0.0f) || !std::isfinite(z)) continue;  // stays black
    ColorRamp((far - z) / span, &out.rgb[3 * i], &out.rgb[3 * i + 1], &out.rgb[3 * i + 2]);
  }
  return out;
}

PointCloud SamplePoints(const PointCloud& cloud, int n, Rng& rng) {
  const int64_t m = cloud.rows();
  if (n <= 0 || m == 0) return PointCloud(0, 3);
  PointCloud out(n, 3);
  if (m < n) {
    for (int i = 0; i < n; ++i) out.row(i) = cloud.row(rng.UniformInt(0, m - 1));
    return out;
  }
  // Partial Fisher-Yates: n distinct rows in random order.
  std::vector<int64_t> index(m);
  std::iota(index.begin(), index.end(), int64_t{0});
  for (int i = 0; i < n; ++i) {
    const int64_t j = rng.UniformInt(i, m - 1);
    std::swap(index[i], index[j]);
    out.row(i) = cloud.row(index[i]);
  }
  return out;
}

PointCloud PointsAboveTable(const PointCloud& cloud_M, double min_height) {
  PointCloud out(cloud_M.rows(), 3);
  int64_t m = 0;
  for (int64_t i = 0; i < cloud_M.rows(); ++i)
    if (cloud_M(i, 2) >= min_height) out.row(m++) = cloud_M.row(i);
  out.conservativeResize(m, 3);
  return out;
}

}  // namespace scn
