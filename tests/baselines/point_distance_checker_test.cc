#include "server/checkers/point_distance_checker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "client/synthetic.h"
#include "core/common/random.h"

namespace scn::service {
namespace {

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
  const PointCloud scene = client::SyntheticTableScene(3000, 11);
  const PointCloud object = client::SyntheticBoxObject(200, Vec3(0.05, 0.03, 0.08), 12);
  auto se = (*checker)->EncodeScene(scene.data(), scene.rows());
  auto oe = (*checker)->EncodeObject(object.data(), object.rows());
  ASSERT_TRUE(se.ok() && oe.ok());
  EXPECT_EQ((*se)->points_in, 3000);
  EXPECT_EQ((*se)->points_kept + (*se)->points_outside, 3000);
  const int n = 300;
  std::vector<float> poses = client::RandomPoses(n, 13, -0.02, 0.25);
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
  const PointCloud scene = client::SyntheticTableScene(1000);
  const PointCloud object = client::SyntheticBoxObject(5000);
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

}  // namespace
}  // namespace scn::service
