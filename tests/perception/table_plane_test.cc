#include "core/perception/table_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/common/random.h"
#include "core/common/status.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/robot_filter.h"
#include "core/perception/workspace_crop.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

// Stages 1-3 on a frame: the cloud the table stage gets.
PointCloud CroppedCloud(const TabletopFrame& f, std::vector<int32_t>* pixel_of_row = nullptr) {
  absl::StatusOr<DepthToCloudResult> cloud = DepthToCloud(f.frame);
  SCN_CHECK(cloud.ok());
  absl::StatusOr<RobotFilterResult> robot = RemoveRobot(
      cloud->cloud_B, f.frame.q, f.frame.finger_opening_m, testing::BuiltInLinks());
  SCN_CHECK(robot.ok());
  absl::StatusOr<WorkspaceCropResult> crop = CropToWorkspace(robot->kept_B);
  SCN_CHECK(crop.ok());
  if (pixel_of_row != nullptr) {
    pixel_of_row->clear();
    for (int32_t i : crop->kept_index) {
      pixel_of_row->push_back(cloud->pixel_index[robot->kept_index[i]]);
    }
  }
  return crop->kept_B;
}

void ExpectTableFound(const TabletopFrame& f, const TablePlaneOptions& options, const char* name) {
  absl::StatusOr<TablePlaneResult> r =
      FindTablePlane(CroppedCloud(f), f.frame.X_BC.translation(), options);
  ASSERT_TRUE(r.ok()) << r.status();
  const double angle = testing::AngleDegrees(r->table_B.normal_B, f.table_B.normal_B);
  // The table's centre (world origin) and its corners, in B.
  const Pose X_BW = f.X_WB.inverse();
  double gap = 0;
  for (const Vec3& p_W : {Vec3(0, 0, 0), Vec3(-0.5, -0.8, 0), Vec3(0.5, 0.8, 0),
                          Vec3(-0.5, 0.8, 0), Vec3(0.5, -0.8, 0)}) {
    gap = std::max(gap, testing::PlaneGap(f.table_B, r->table_B, X_BW * p_W));
  }
  std::printf("%s: normal off by %.4f deg, plane off by %.2f mm over the table, %lld of %lld "
              "fitted points inliers\n",
              name, angle, 1000 * gap, (long long)r->num_ransac_inliers,
              (long long)r->num_fit_points);
  EXPECT_LT(angle, 1.0) << name;
  EXPECT_LT(gap, 0.005) << name;
  EXPECT_GT(r->table_B.normal_B.z(), 0.99) << name;  // up, towards the camera
  EXPECT_EQ(int64_t(r->table_index.size() + r->below_index.size() + r->above_index.size()),
            r->num_input);
}

TEST(TablePlaneTest, FindsTheTableWithin5mmAnd1Degree) {
  ExpectTableFound(testing::CleanFrame(), TablePlaneOptions(), "noise-free");
  TablePlaneOptions noisy;
  noisy.distance_threshold_m = 0.02;  // about 3 sigma of the depth noise at 1.7 m
  ExpectTableFound(testing::NoisyFrame(), noisy, "noisy");
}

// Table pixels are table points; object pixels clear of the band are above.
TEST(TablePlaneTest, SplitsTableFromObjects) {
  const TabletopFrame& f = testing::CleanFrame();
  std::vector<int32_t> pixel;
  const PointCloud cloud_B = CroppedCloud(f, &pixel);
  absl::StatusOr<TablePlaneResult> r = FindTablePlane(cloud_B, f.frame.X_BC.translation());
  ASSERT_TRUE(r.ok()) << r.status();
  const std::vector<int32_t> seg = testing::SegmentsOf(f, pixel);
  int64_t table_above = 0;
  for (int32_t i : r->above_index) table_above += seg[i] == f.table_segment ? 1 : 0;
  EXPECT_EQ(table_above, 0);
  int64_t high_object_not_above = 0;
  for (int32_t i : r->table_index) {
    const double h = f.table_B.SignedDistance(cloud_B.row(i).transpose().cast<double>());
    high_object_not_above += (seg[i] != f.table_segment && h > 0.012) ? 1 : 0;
  }
  EXPECT_EQ(high_object_not_above, 0);
  EXPECT_EQ(r->above_B.rows(), int64_t(r->above_index.size()));
}

// A cloud that is only a wall (normal along x) has no table within the tilt limit.
TEST(TablePlaneTest, WallIsNotATable) {
  Rng rng(3);
  PointCloud wall(2000, 3);
  for (int i = 0; i < 2000; ++i) {
    wall.row(i) << 1.0f, float(rng.Uniform(-0.5, 0.5)), float(rng.Uniform(0.0, 0.6));
  }
  EXPECT_EQ(FindTablePlane(wall, Vec3(0, 0, 1)).status().code(), absl::StatusCode::kNotFound);
  TablePlaneOptions any;
  any.max_tilt_rad = 0;  // any orientation: the wall is a plane
  absl::StatusOr<TablePlaneResult> r = FindTablePlane(wall, Vec3(0, 0, 1), any);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(std::abs(r->table_B.normal_B.x()), 1.0, 1e-3);
  EXPECT_LT(r->table_B.normal_B.x(), 0);  // towards the viewpoint at x = 0
}

TEST(TablePlaneTest, BadInput) {
  PointCloud two(2, 3);
  two.setZero();
  EXPECT_EQ(FindTablePlane(two, Vec3(0, 0, 1)).status().code(), absl::StatusCode::kNotFound);
  PointCloud cloud(3, 3);
  cloud << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  TablePlaneOptions o;
  o.distance_threshold_m = 0;
  EXPECT_EQ(FindTablePlane(cloud, Vec3(0, 0, 1), o).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud(2, 2) = NAN;
  EXPECT_EQ(FindTablePlane(cloud, Vec3(0, 0, 1)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::perception
