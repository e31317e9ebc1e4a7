#include "core/world/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace scn {
namespace {

// Azimuth, elevation and distance of a camera pose about `target_W`, in the
// convention of MakeCamera (azimuth 0: camera on the -x side).
struct Spherical {
  double azimuth, elevation, distance;
};
Spherical Recover(const Camera& camera, const Vec3& target_W) {
  const Vec3 r = camera.X_WC.translation() - target_W;
  const double horizontal = std::hypot(r.x(), r.y());
  return {std::atan2(-r.y(), -r.x()), std::atan2(r.z(), horizontal), r.norm()};
}

TEST(CameraTest, AzimuthZeroLooksAlongPlusX) {
  const Camera camera = MakeCamera(0.0, 0.8, 1.7);
  const Vec3 eye = camera.X_WC.translation();
  EXPECT_NEAR(eye.x(), -1.7 * std::cos(0.8), 1e-12);
  EXPECT_NEAR(eye.y(), 0.0, 1e-12);
  EXPECT_NEAR(eye.z(), 1.7 * std::sin(0.8), 1e-12);
  const Vec3 z_W = camera.X_WC.linear().col(2);
  EXPECT_GT(z_W.x(), 0.5);  // faces +x
  EXPECT_LT(z_W.z(), 0.0);  // and down onto the table
  // Image x axis horizontal, image y (down) has a negative world z component.
  EXPECT_NEAR(camera.X_WC.linear().col(0).z(), 0.0, 1e-12);
  EXPECT_LT(camera.X_WC.linear().col(1).z(), 0.0);

  // Positive azimuth turns the camera counter-clockwise seen from above.
  const Vec3 eye_pos = MakeCamera(0.2, 0.8, 1.7).X_WC.translation();
  EXPECT_LT(eye_pos.y(), 0.0);
}

TEST(CameraTest, SampleCameraStaysInRangeAndLooksAtTarget) {
  Rng rng(42);
  const Vec3 target(0.1, -0.2, 0.05);
  const CameraPoseRange range;
  double az_lo = 1e9, az_hi = -1e9, el_lo = 1e9, el_hi = -1e9, d_lo = 1e9, d_hi = -1e9;
  for (int i = 0; i < 1000; ++i) {
    const Camera camera = SampleCamera(rng, target, range);
    const Spherical s = Recover(camera, target);
    ASSERT_GE(s.azimuth, range.azimuth_min - 1e-9);
    ASSERT_LE(s.azimuth, range.azimuth_max + 1e-9);
    ASSERT_GE(s.elevation, range.elevation_min - 1e-9);
    ASSERT_LE(s.elevation, range.elevation_max + 1e-9);
    ASSERT_GE(s.distance, range.distance_min - 1e-9);
    ASSERT_LE(s.distance, range.distance_max + 1e-9);
    az_lo = std::min(az_lo, s.azimuth), az_hi = std::max(az_hi, s.azimuth);
    el_lo = std::min(el_lo, s.elevation), el_hi = std::max(el_hi, s.elevation);
    d_lo = std::min(d_lo, s.distance), d_hi = std::max(d_hi, s.distance);

    // The optical axis passes through the target, which projects onto (cx, cy).
    const Pose X_CW = camera.X_WC.inverse();
    const Vec3 p_C = X_CW * target;
    EXPECT_NEAR(p_C.x(), 0.0, 1e-9);
    EXPECT_NEAR(p_C.y(), 0.0, 1e-9);
    EXPECT_NEAR(p_C.z(), s.distance, 1e-9);
    EXPECT_NEAR((camera.X_WC.linear().transpose() * camera.X_WC.linear() - Mat3::Identity())
                    .cwiseAbs()
                    .maxCoeff(),
                0.0, 1e-12);
    EXPECT_GT(camera.X_WC.linear().determinant(), 0.0);
  }
  // The draws fill the ranges.
  EXPECT_LT(az_lo, range.azimuth_min + 0.02);
  EXPECT_GT(az_hi, range.azimuth_max - 0.02);
  EXPECT_LT(el_lo, range.elevation_min + 0.02);
  EXPECT_GT(el_hi, range.elevation_max - 0.02);
  EXPECT_LT(d_lo, range.distance_min + 0.03);
  EXPECT_GT(d_hi, range.distance_max - 0.03);
}

TEST(CameraTest, SampleCameraIsDeterministic) {
  Rng a(7), b(7);
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(SampleCamera(a).X_WC.isApprox(SampleCamera(b).X_WC, 0.0));
  }
}

DepthImage ConstantImage(int w, int h, float z) {
  DepthImage image;
  image.width = w;
  image.height = h;
  image.depth.assign(size_t(w) * h, z);
  image.segment.assign(size_t(w) * h, 3);
  return image;
}

TEST(CameraTest, AddDepthNoiseIsDeterministicWithRightDropout) {
  const DepthImage clean = ConstantImage(640, 480, 1.5f);
  DepthNoiseOptions options;
  options.dropout = 0.05;
  DepthImage a = clean, b = clean, c = clean;
  Rng ra(11), rb(11), rc(12);
  AddDepthNoise(&a, options, ra);
  AddDepthNoise(&b, options, rb);
  AddDepthNoise(&c, options, rc);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.segment, b.segment);
  EXPECT_NE(a.depth, c.depth);

  size_t dropped = 0, kept = 0;
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] == 0.0f) {
      ++dropped;
      EXPECT_EQ(a.segment[i], -1);
    } else {
      ++kept;
      EXPECT_EQ(a.segment[i], 3);
      const double e = a.depth[i] - 1.5;
      sum += e;
      sum2 += e * e;
    }
  }
  const double fraction = double(dropped) / a.depth.size();
  EXPECT_NEAR(fraction, 0.05, 0.003);
  const double sigma = options.sigma_base + options.sigma_quadratic * 1.5 * 1.5;
  EXPECT_NEAR(sum / kept, 0.0, 1e-4);
  EXPECT_NEAR(std::sqrt(sum2 / kept), sigma, 0.03 * sigma);

  // No-hit pixels stay no-hit.
  DepthImage empty = ConstantImage(8, 8, 0.0f);
  Rng rd(1);
  AddDepthNoise(&empty, options, rd);
  for (float z : empty.depth) EXPECT_EQ(z, 0.0f);
}

TEST(CameraTest, EdgeDropoutTakesDepthStepsAndHoleRims) {
  // Left half 1 m, right half 2 m, a hole of no-hit pixels in the left half.
  DepthImage clean = ConstantImage(40, 30, 1.0f);
  for (int v = 0; v < 30; ++v)
    for (int u = 20; u < 40; ++u) clean.depth[size_t(v) * 40 + u] = 2.0f;
  for (int v = 10; v < 15; ++v)
    for (int u = 5; u < 10; ++u) clean.depth[size_t(v) * 40 + u] = 0.0f;
  DepthNoiseOptions options;
  options.sigma_base = options.sigma_quadratic = 0.0;
  options.dropout = 0.0;
  options.edge_dropout = 1.0;
  DepthImage noisy = clean;
  Rng rng(3);
  AddDepthNoise(&noisy, options, rng);
  for (int v = 0; v < 30; ++v) {
    for (int u = 0; u < 40; ++u) {
      const size_t i = size_t(v) * 40 + u;
      const bool hole = v >= 10 && v < 15 && u >= 5 && u < 10;
      const bool step = u == 19 || u == 20;
      const bool rim = !hole && ((v >= 9 && v <= 15 && u >= 5 && u < 10 && (v == 9 || v == 15)) ||
                                 (v >= 10 && v < 15 && (u == 4 || u == 10)));
      if (hole || step || rim) {
        EXPECT_EQ(noisy.depth[i], 0.0f) << u << "," << v;
      } else {
        EXPECT_EQ(noisy.depth[i], clean.depth[i]) << u << "," << v;
      }
    }
  }
  // Off, nothing is dropped.
  options.edge_dropout = 0.0;
  DepthImage kept = clean;
  AddDepthNoise(&kept, options, rng);
  EXPECT_EQ(kept.depth, clean.depth);
}

TEST(CameraTest, DeprojectProjectRoundTrip) {
  const Camera camera = MakeCamera(0.1, 0.7, 1.8);
  DepthImage image = ConstantImage(640, 480, 0.0f);
  Rng rng(3);
  for (size_t i = 0; i < image.depth.size(); ++i) {
    image.depth[i] = rng.Uniform() < 0.2 ? 0.0f : static_cast<float>(rng.Uniform(0.5, 3.0));
    image.segment[i] = static_cast<int32_t>(i % 3);
  }
  const PointCloud cloud_W = Deproject(image, camera);
  const auto uvz = Project(cloud_W, camera);
  ASSERT_EQ(uvz.rows(), cloud_W.rows());
  int64_t row = 0;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const float z = image.at(u, v);
      if (z == 0.0f) continue;
      ASSERT_LT(row, uvz.rows());
      EXPECT_NEAR(uvz(row, 0), u, 1e-2);
      EXPECT_NEAR(uvz(row, 1), v, 1e-2);
      EXPECT_NEAR(uvz(row, 2), z, 1e-5);
      ++row;
    }
  }
  EXPECT_EQ(row, uvz.rows());

  // The segment filter keeps exactly that mesh's valid pixels.
  const PointCloud seg1 = Deproject(image, camera, 1);
  int64_t expected = 0;
  for (size_t i = 0; i < image.depth.size(); ++i) {
    expected += (image.depth[i] > 0 && image.segment[i] == 1) ? 1 : 0;
  }
  EXPECT_EQ(seg1.rows(), expected);

  // Points behind the camera report depth <= 0.
  PointCloud behind(1, 3);
  behind.row(0) = (camera.X_WC * Vec3(0, 0, -1)).cast<float>().transpose();
  EXPECT_LE(Project(behind, camera)(0, 2), 0.0);
}

TEST(CameraTest, DeprojectMatchesPinholeModel) {
  Camera camera;  // identity pose: world == camera frame
  DepthImage image = ConstantImage(640, 480, 0.0f);
  const int u = 500, v = 100;
  image.depth[size_t(v) * 640 + u] = 2.0f;
  const PointCloud p = Deproject(image, camera);
  ASSERT_EQ(p.rows(), 1);
  const CameraIntrinsics& k = camera.intrinsics;
  EXPECT_NEAR(p(0, 0), (u - k.cx) * 2.0 / k.fx, 1e-6);
  EXPECT_NEAR(p(0, 1), (v - k.cy) * 2.0 / k.fy, 1e-6);
  EXPECT_NEAR(p(0, 2), 2.0, 1e-6);
}

TEST(CameraTest, DepthToImageNearBrightFarDarkMissBlack) {
  DepthImage image = ConstantImage(3, 1, 0.0f);
  image.depth = {1.0f, 2.0f, 0.0f};
  const RgbImage rgb = DepthToImage(image);
  ASSERT_EQ(rgb.width, 3);
  ASSERT_EQ(rgb.height, 1);
  uint8_t r, g, b;
  ColorRamp(1.0, &r, &g, &b);
  EXPECT_EQ(rgb.rgb[0], r);
  EXPECT_EQ(rgb.rgb[1], g);
  EXPECT_EQ(rgb.rgb[2], b);
  ColorRamp(0.0, &r, &g, &b);
  EXPECT_EQ(rgb.rgb[3], r);
  EXPECT_EQ(rgb.rgb[4], g);
  EXPECT_EQ(rgb.rgb[5], b);
  EXPECT_EQ(rgb.rgb[6], 0);
  EXPECT_EQ(rgb.rgb[7], 0);
  EXPECT_EQ(rgb.rgb[8], 0);
}

TEST(CameraTest, SamplePoints) {
  PointCloud cloud(100, 3);
  for (int i = 0; i < 100; ++i) cloud.row(i) << float(i), 0.0f, 0.0f;
  Rng rng(5);
  const PointCloud sub = SamplePoints(cloud, 60, rng);
  ASSERT_EQ(sub.rows(), 60);
  std::set<float> distinct;
  for (int i = 0; i < sub.rows(); ++i) distinct.insert(sub(i, 0));
  EXPECT_EQ(distinct.size(), 60u);  // without replacement when enough points

  const PointCloud more = SamplePoints(cloud, 1000, rng);
  ASSERT_EQ(more.rows(), 1000);
  for (int i = 0; i < more.rows(); ++i) {
    EXPECT_GE(more(i, 0), 0.0f);
    EXPECT_LT(more(i, 0), 100.0f);
  }
  EXPECT_EQ(SamplePoints(PointCloud(0, 3), 10, rng).rows(), 0);
  EXPECT_EQ(SamplePoints(cloud, 0, rng).rows(), 0);

  Rng a(9), b(9);
  EXPECT_EQ(SamplePoints(cloud, 30, a), SamplePoints(cloud, 30, b));
}

}  // namespace
}  // namespace scn
