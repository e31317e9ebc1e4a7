#include "core/perception/perceive.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/perception/label_image.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

TEST(PerceiveTest, CountsAddUpAndLabelsCoverThePixels) {
  const TabletopFrame& f = testing::CleanFrame();
  absl::StatusOr<PerceptionResult> r = Perceive(f.frame, testing::BuiltInLinks());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->num_points, r->num_robot_points + r->num_outside_workspace + r->num_table_points +
                               r->num_below_table + r->num_object_points);
  int64_t clustered = 0;
  for (const Cluster& c : r->clusters) clustered += int64_t(c.index.size());
  EXPECT_EQ(r->num_object_points, clustered + r->num_unclustered);
  ASSERT_EQ(r->pixel_label.size(), size_t(640 * 480));
  int64_t robot = 0, table = 0, outside = 0;
  for (int32_t l : r->pixel_label) {
    robot += l == kLabelRobot;
    table += l == kLabelTable;
    outside += l == kLabelOutsideWorkspace;
  }
  EXPECT_EQ(robot, r->num_robot_points);
  EXPECT_EQ(table, r->num_table_points);
  EXPECT_EQ(outside, r->num_outside_workspace);
  EXPECT_GT(outside, 10000);  // the floor
  // The floor is outside the workspace; the robot's pixels are robot.
  for (size_t p = 0; p < r->pixel_label.size(); ++p) {
    if (f.rendered.segment[p] == f.floor_segment) {
      ASSERT_EQ(r->pixel_label[p], kLabelOutsideWorkspace);
    }
  }
  EXPECT_TRUE(r->has_target);
  EXPECT_GE(r->times.total_ms, r->times.cloud_ms + r->times.robot_ms + r->times.table_ms);
  EXPECT_TRUE(DrawPixelLabels(r->pixel_label, 640, 480).ok());
  EXPECT_FALSE(DrawPixelLabels(r->pixel_label, 640, 479).ok());
}

TEST(PerceiveTest, Deterministic) {
  const TabletopFrame& f = testing::CleanFrame();
  absl::StatusOr<PerceptionResult> a = Perceive(f.frame, testing::BuiltInLinks());
  absl::StatusOr<PerceptionResult> b = Perceive(f.frame, testing::BuiltInLinks());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->pixel_label, b->pixel_label);
  EXPECT_EQ(a->table_B.normal_B, b->table_B.normal_B);
  EXPECT_EQ(a->target.normals_B, b->target.normals_B);
}

TEST(PerceiveTest, BadFramesAreInvalidArgument) {
  const DepthFrame good = testing::CleanFrame().frame;
  DepthFrame nan = good;
  nan.depth_m[100] = std::numeric_limits<float>::quiet_NaN();
  DepthFrame empty = good;
  empty.depth_m.clear();
  DepthFrame wrong_size = good;
  wrong_size.intrinsics.height = 240;
  DepthFrame bad_pose = good;
  bad_pose.X_BC.linear() = Mat3::Zero();
  for (const DepthFrame* f : {&nan, &empty, &wrong_size, &bad_pose}) {
    EXPECT_EQ(Perceive(*f, testing::BuiltInLinks()).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  PerceptionOptions o;
  o.workspace.workspace_B.min = Vec3(1, 1, 1);
  o.workspace.workspace_B.max = Vec3(0, 0, 0);
  EXPECT_EQ(Perceive(good, testing::BuiltInLinks(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// An image of nothing but the floor far away: no table.
TEST(PerceiveTest, NoTableIsNotFound) {
  DepthFrame f = testing::CleanFrame().frame;
  std::fill(f.depth_m.begin(), f.depth_m.end(), 0.0f);
  EXPECT_EQ(Perceive(f, testing::BuiltInLinks()).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace scn::perception
