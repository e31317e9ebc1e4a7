#include "core/baselines/point_distance_checker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/random.h"
#include "core/geometry/pose.h"

namespace scn::baselines {
namespace {

// A table top (z = 0) with a few boxes' surfaces on it, n points in M.
PointCloud TableScene(int64_t n, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud(n, 3);
  for (int64_t i = 0; i < n; ++i) {
    if (i % 2 == 0) {  // table
      cloud.row(i) << rng.Uniform(-0.5, 0.5), rng.Uniform(-0.8, 0.8), 0.0;
    } else {  // box tops 10 cm above the table around four centres
      const int b = static_cast<int>(i / 2) % 4;
      cloud.row(i) << -0.3 + 0.2 * b + rng.Uniform(-0.05, 0.05), rng.Uniform(-0.3, 0.3), 0.1;
    }
  }
  return cloud;
}

// n points on the surface of a box of full sizes `size` centred at O.
PointCloud BoxObject(int64_t n, const Vec3& size, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud(n, 3);
  for (int64_t i = 0; i < n; ++i) {
    Vec3 p(rng.Uniform(-0.5, 0.5) * size.x(), rng.Uniform(-0.5, 0.5) * size.y(),
           rng.Uniform(-0.5, 0.5) * size.z());
    const int axis = static_cast<int>(i % 3);
    p[axis] = (i % 2 ? 0.5 : -0.5) * size[axis];
    cloud.row(i) = p.transpose().cast<float>();
  }
  return cloud;
}

// n random poses over the table: random rotation, centre z in [z_min, z_max].
std::vector<float> RandomPoses(int n, uint64_t seed, double z_min, double z_max) {
  Rng rng(seed);
  std::vector<float> rows(12 * n);
  for (int q = 0; q < n; ++q)
    PoseToRow12(MakePose(RandomRotation(rng), Vec3(rng.Uniform(-0.45, 0.45),
                                                   rng.Uniform(-0.75, 0.75),
                                                   rng.Uniform(z_min, z_max))),
                rows.data() + 12 * q);
  return rows;
}

// Brute force reference: min distance between posed object points and
// scene points inside the volume.
bool BruteCollides(const PointCloud& scene, const Aabb& vol, const PointCloud& object,
                   const float* pose, double clearance) {
  const Pose X = PoseFromRow12(pose);
  for (int64_t j = 0; j < object.rows(); ++j) {
    const Vec3 p = X * object.row(j).transpose().cast<double>();
    for (int64_t i = 0; i < scene.rows(); ++i) {
      const Vec3 s = scene.row(i).transpose().cast<double>();
      if (!vol.Contains(s)) continue;
      if ((p - s).norm() < clearance) return true;
    }
  }
  return false;
}

TEST(PointDistanceChecker, MatchesBruteForce) {
  PointDistanceOptions opt;
  opt.clearance = 0.02;
  opt.max_object_points = 0;
  auto checker = PointDistanceChecker::Create(opt);
  ASSERT_TRUE(checker.ok()) << checker.status();
  const PointCloud scene = TableScene(3000, 11);
  const PointCloud object = BoxObject(200, Vec3(0.05, 0.03, 0.08), 12);
  auto se = (*checker)->EncodeScene(scene.data(), scene.rows());
  auto oe = (*checker)->EncodeObject(object.data(), object.rows());
  ASSERT_TRUE(se.ok() && oe.ok());
  EXPECT_EQ((*se)->points_in, 3000);
  EXPECT_EQ((*se)->points_kept + (*se)->points_outside, 3000);
  const int n = 300;
  std::vector<float> poses = RandomPoses(n, 13, -0.02, 0.25);
  std::vector<float> p(n);
  std::vector<uint8_t> oov(n);
  ASSERT_TRUE((*checker)->ScorePoses(**se, **oe, poses.data(), n, p.data(), oov.data()).ok());
  int collisions = 0;
  for (int q = 0; q < n; ++q) {
    ASSERT_EQ(oov[q], 0) << q;
    const bool expected = BruteCollides(scene, opt.volume_M, object, poses.data() + 12 * q, 0.02);
    EXPECT_EQ(p[q] > 0.5f, expected) << "pose " << q;
    collisions += expected;
  }
  EXPECT_GT(collisions, 20);  // the test exercises both answers
  EXPECT_LT(collisions, n - 20);
}

TEST(PointDistanceChecker, OutOfVolumeAndSubsampling) {
  auto checker = PointDistanceChecker::Create(PointDistanceOptions{});
  ASSERT_TRUE(checker.ok());
  const PointCloud scene = TableScene(1000, 1);
  const PointCloud object = BoxObject(5000, Vec3(0.06, 0.04, 0.10), 2);
  auto se = (*checker)->EncodeScene(scene.data(), scene.rows());
  auto oe = (*checker)->EncodeObject(object.data(), object.rows());
  ASSERT_TRUE(se.ok() && oe.ok());
  EXPECT_EQ((*oe)->points_in, 5000);
  EXPECT_LT((*oe)->bytes(), 5000u * 12);                          // kept at most 1024 points
  float poses[24] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 2.0f, 0, 0.1f,    // x = 2 m: outside
                     1, 0, 0, 0, 1, 0, 0, 0, 1, 0,    0, 0.05f};  // resting on the table
  float p[2];
  uint8_t oov[2];
  ASSERT_TRUE((*checker)->ScorePoses(**se, **oe, poses, 2, p, oov).ok());
  EXPECT_EQ(oov[0], 1);
  EXPECT_EQ(p[0], 0.f);
  EXPECT_EQ(oov[1], 0);
  EXPECT_EQ(p[1], 1.f);
}

TEST(PointDistanceChecker, RejectsBadOptionsAndForeignEncodings) {
  PointDistanceOptions bad;
  bad.clearance = 0.0001;
  EXPECT_EQ(PointDistanceChecker::Create(bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad.clearance = 0.01;
  bad.volume_M = Aabb{Vec3(0, 0, 0), Vec3(0, 1, 1)};
  EXPECT_EQ(PointDistanceChecker::Create(bad).status().code(), absl::StatusCode::kInvalidArgument);
  auto checker = PointDistanceChecker::Create(PointDistanceOptions{});
  ASSERT_TRUE(checker.ok());
  const float nan_cloud[3] = {0, std::nanf(""), 0};
  EXPECT_EQ((*checker)->EncodeScene(nan_cloud, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*checker)->capabilities().name, "point-distance");
  EXPECT_TRUE((*checker)->capabilities().exact);
}

// An object point far from the centroid (1e30 m: beyond int's range once
// divided by the cell size) must be handled, not converted to int (undefined
// behaviour, a crash in the service before the fix). Far points are simply
// far from every scene point; the pose is scored on the others.
TEST(PointDistanceChecker, FarObjectPointsAreHandled) {
  auto checker = PointDistanceChecker::Create(PointDistanceOptions{});
  ASSERT_TRUE(checker.ok());
  const float scene[3] = {0, 0, 0};
  const float far[6] = {1e30f, 0, 0, -1e30f, 0, 0};  // centroid (0, 0, 0)
  const float near_and_far[9] = {1e30f, 0, 0, -1e30f, 0, 0, 0, 0, 0};
  auto se = (*checker)->EncodeScene(scene, 1);
  auto far_object = (*checker)->EncodeObject(far, 2);
  auto mixed_object = (*checker)->EncodeObject(near_and_far, 3);
  ASSERT_TRUE(se.ok() && far_object.ok() && mixed_object.ok());
  // Centroid (0, 0, 0.1) and (0, 0, 0): both in the volume.
  const float poses[24] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.1f,
                           1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  float p[2];
  uint8_t oov[2];
  ASSERT_TRUE((*checker)->ScorePoses(**se, **far_object, poses, 2, p, oov).ok());
  EXPECT_EQ(oov[0], 0);
  EXPECT_EQ(p[0], 0.f);  // both points ~1e30 m away
  EXPECT_EQ(p[1], 0.f);
  ASSERT_TRUE((*checker)->ScorePoses(**se, **mixed_object, poses, 2, p, oov).ok());
  EXPECT_EQ(p[0], 0.f);  // the near point sits 10 cm above the scene point
  EXPECT_EQ(p[1], 1.f);  // and on it here
}

}  // namespace
}  // namespace scn::baselines
