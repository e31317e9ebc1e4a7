#include "core/perception/robot_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include "core/perception/depth_to_cloud.h"
#include "core/perception/tabletop_frame.h"
#include "core/world/shapes.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

using testing::BuiltInLinks;
using testing::CleanFrame;

bool IsLink(const TabletopFrame& f, int32_t segment) {
  for (int s : f.link_segment) {
    if (s >= 0 && s == segment) return true;
  }
  return false;
}

struct RemovalCounts {
  int64_t robot_pixels = 0;       // ground truth: points on a link
  int64_t removed = 0;
  int64_t robot_left = 0;         // ground truth link points kept
  int64_t near_links_left = 0;    // kept points within 1 cm of a link surface
  int64_t other_removed = 0;      // non-robot points removed with them
};

RemovalCounts RunRemoval(const TabletopFrame& f, const panda::LinkCollisionModel& links,
                         const RobotFilterOptions& options = {}) {
  RemovalCounts c;
  absl::StatusOr<DepthToCloudResult> cloud = DepthToCloud(f.frame);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  if (!cloud.ok()) return c;
  absl::StatusOr<RobotFilterResult> r =
      RemoveRobot(cloud->cloud_B, f.frame.q, f.frame.finger_opening_m, links, options);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return c;
  const std::vector<int32_t> seg = testing::SegmentsOf(f, cloud->pixel_index);
  for (int32_t s : seg) c.robot_pixels += IsLink(f, s) ? 1 : 0;
  c.removed = r->num_removed();
  for (int32_t i : r->kept_index) c.robot_left += IsLink(f, seg[i]) ? 1 : 0;
  for (int32_t i : r->removed_index) c.other_removed += IsLink(f, seg[i]) ? 0 : 1;
  c.near_links_left = testing::CountNearLinks(f, r->kept_B, 0.01);
  EXPECT_EQ(int64_t(r->kept_index.size()) + c.removed, r->num_input);
  int64_t per_link = 0;
  for (int64_t n : r->removed_per_link) per_link += n;
  EXPECT_EQ(per_link, c.removed);
  return c;
}

void Print(const char* what, const RemovalCounts& c) {
  std::printf("%s: %lld robot points, %lld removed, %lld robot points left, %lld points left "
              "within 1 cm of a link, %lld other points removed\n",
              what, (long long)c.robot_pixels, (long long)c.removed, (long long)c.robot_left,
              (long long)c.near_links_left, (long long)c.other_removed);
}

// The built-in capsule model renders and removes the same shapes: every robot
// point goes and nothing is left within 1 cm of a link.
TEST(RobotFilterTest, RobotPointsGoneFromRenderedFrame) {
  const RemovalCounts c = RunRemoval(CleanFrame(), BuiltInLinks());
  Print("built-in links", c);
  EXPECT_GT(c.robot_pixels, 2000);  // the arm is in the picture
  EXPECT_EQ(c.robot_left, 0);
  EXPECT_LE(c.near_links_left, 5);
  // The hand is well above the table and the objects: almost nothing else goes.
  EXPECT_LE(c.other_removed, c.robot_pixels / 100);
}

// Depth noise (sigma about 5 mm at 1.7 m) pushes a few link points beyond
// the margin; they are counted, and none is left within 1 cm of a link.
TEST(RobotFilterTest, NoisyFrameLeavesFewRobotPoints) {
  for (const double margin : {0.005, 0.01, 0.015, 0.02}) {
    RobotFilterOptions o;
    o.margin_m = margin;
    const RemovalCounts c = RunRemoval(testing::NoisyFrame(), BuiltInLinks(), o);
    Print(("noisy, margin " + std::to_string(margin) + " m").c_str(), c);
    if (margin == RobotFilterOptions().margin_m) {
      EXPECT_LE(c.near_links_left, 5);
      EXPECT_LE(c.robot_left, c.robot_pixels / 100);
    }
  }
}

// The fingertips 1 cm above the table, beside an object: the robot still
// goes, and only table points within the margin of the fingers go with it.
TEST(RobotFilterTest, GripperJustAboveTheTable) {
  absl::StatusOr<std::shared_ptr<ObjectSource>> source = ObjectSource::Create({});
  ASSERT_TRUE(source.ok());
  TabletopFrameOptions o;
  o.tcp_target_W = Vec3(0.15, 0.0, 0.02);
  absl::StatusOr<TabletopFrame> f = RenderTabletopFrame(**source, BuiltInLinks(), o);
  ASSERT_TRUE(f.ok()) << f.status();
  const RemovalCounts c = RunRemoval(*f, BuiltInLinks());
  Print("fingertips 1 cm above the table", c);
  EXPECT_EQ(c.robot_left, 0);
  EXPECT_LE(c.near_links_left, 5);
  EXPECT_GT(c.other_removed, 0);     // the table under the fingertips
  EXPECT_LT(c.other_removed, 2000);  // and no more than that
}

// With no robot in the picture, the filter at the same q removes nothing.
TEST(RobotFilterTest, RemovesNothingWhenTheRobotIsNotSeen) {
  const RemovalCounts c = RunRemoval(testing::FrameWithoutRobot(), BuiltInLinks());
  EXPECT_EQ(c.robot_pixels, 0);
  EXPECT_EQ(c.removed, 0);
}

// A wrong joint state (the arm swung away) leaves the robot in the cloud:
// the filter really uses q.
TEST(RobotFilterTest, WrongJointStateLeavesTheRobot) {
  const TabletopFrame& f = CleanFrame();
  absl::StatusOr<DepthToCloudResult> cloud = DepthToCloud(f.frame);
  ASSERT_TRUE(cloud.ok());
  panda::JointVector q = f.frame.q;
  q[0] += 1.0;
  absl::StatusOr<RobotFilterResult> r =
      RemoveRobot(cloud->cloud_B, q, f.frame.finger_opening_m, BuiltInLinks());
  ASSERT_TRUE(r.ok());
  EXPECT_GT(testing::CountNearLinks(f, r->kept_B, 0.01), 1000);
}

// The collision meshes of franka_description, rendered and removed by mesh
// distance (the model's other source).
TEST(RobotFilterTest, MeshLinkModelRemovesItsRenderedLinks) {
  const std::string dir = std::string(SCN_SHARED_DIR) + "/assets/franka_panda";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no shared assets at " << dir;
  absl::StatusOr<panda::LinkCollisionModel> links = panda::LinkCollisionModel::LoadMeshDirectory(dir);
  ASSERT_TRUE(links.ok()) << links.status();
  absl::StatusOr<std::shared_ptr<ObjectSource>> source = ObjectSource::Create({});
  ASSERT_TRUE(source.ok());
  TabletopFrameOptions o;
  o.q = CleanFrame().frame.q;
  absl::StatusOr<TabletopFrame> f = RenderTabletopFrame(**source, *links, o);
  ASSERT_TRUE(f.ok()) << f.status();
  const RemovalCounts c = RunRemoval(*f, *links);
  Print("mesh links", c);
  EXPECT_GT(c.robot_pixels, 2000);
  EXPECT_EQ(c.robot_left, 0);
  EXPECT_LE(c.near_links_left, 5);
  // The product default, the built-in capsules, on the robot as its meshes
  // render it: the capsules were fitted around these meshes.
  const RemovalCounts b = RunRemoval(*f, BuiltInLinks());
  Print("mesh-rendered robot, built-in capsules removing", b);
  EXPECT_LE(b.robot_left, 5);
  EXPECT_LE(b.near_links_left, 5);
}

TEST(RobotFilterTest, BadArgumentsAreInvalidArgument) {
  PointCloud cloud(2, 3);
  cloud << 0.5f, 0.f, 0.f, 0.6f, 0.f, 0.f;
  const panda::JointVector q = panda::JointVector::Zero();
  RobotFilterOptions o;
  o.margin_m = -0.01;
  EXPECT_EQ(RemoveRobot(cloud, q, 0.0, BuiltInLinks(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
  panda::JointVector bad = q;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(RemoveRobot(cloud, bad, 0.0, BuiltInLinks()).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud(1, 2) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(RemoveRobot(cloud, q, 0.0, BuiltInLinks()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::perception
