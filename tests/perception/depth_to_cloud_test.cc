#include "core/perception/depth_to_cloud.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/geometry/pose.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

using testing::CleanFrame;

TEST(DepthToCloudTest, TablePixelsLandOnTheTrueTableInB) {
  const TabletopFrame& f = CleanFrame();
  absl::StatusOr<DepthToCloudResult> r = DepthToCloud(f.frame);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->num_pixels, 640 * 480);
  EXPECT_EQ(r->num_points() + r->num_no_return + r->num_out_of_range, r->num_pixels);
  ASSERT_EQ(int64_t(r->pixel_index.size()), r->num_points());
  const std::vector<int32_t> seg = testing::SegmentsOf(f, r->pixel_index);
  // The table is a 5 cm thick box: its top at distance 0, its front side below.
  int64_t table = 0, top = 0;
  for (int64_t i = 0; i < r->num_points(); ++i) {
    if (seg[i] != f.table_segment) continue;
    ++table;
    const double d = f.table_B.SignedDistance(r->cloud_B.row(i).transpose().cast<double>());
    ASSERT_LE(d, 1e-4);
    ASSERT_GE(d, -0.05 - 1e-4);
    top += std::abs(d) <= 1e-4 ? 1 : 0;
  }
  EXPECT_GT(top, 50000);
  EXPECT_GT(double(top), 0.95 * double(table));
}

TEST(DepthToCloudTest, RowsProjectBackToTheirPixels) {
  const TabletopFrame& f = CleanFrame();
  absl::StatusOr<DepthToCloudResult> r = DepthToCloud(f.frame);
  ASSERT_TRUE(r.ok()) << r.status();
  Camera camera_B;
  camera_B.intrinsics = f.frame.intrinsics;
  camera_B.X_WC = f.frame.X_BC;
  const auto uvz = Project(r->cloud_B, camera_B);
  for (int64_t i = 0; i < r->num_points(); i += 997) {
    const int p = r->pixel_index[i];
    EXPECT_NEAR(uvz(i, 0), p % 640, 1e-2);
    EXPECT_NEAR(uvz(i, 1), p / 640, 1e-2);
    EXPECT_NEAR(uvz(i, 2), f.frame.depth_m[p], 1e-5);
  }
}

TEST(DepthToCloudTest, RawDepthWithScaleMatchesMetres) {
  const TabletopFrame& f = CleanFrame();
  DepthFrame raw = f.frame;
  raw.depth_m.clear();
  raw.depth_scale_m = 0.0005;
  for (float z : f.frame.depth_m) raw.depth_raw.push_back(uint16_t(std::lround(z / 0.0005)));
  absl::StatusOr<DepthToCloudResult> a = DepthToCloud(f.frame), b = DepthToCloud(raw);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->num_points(), b->num_points());
  EXPECT_EQ(a->pixel_index, b->pixel_index);
  // Quantisation: half a raw unit along the ray, times at most ~1.5 for the ray's slant.
  EXPECT_LT((a->cloud_B - b->cloud_B).cwiseAbs().maxCoeff(), 0.0005);
}

TEST(DepthToCloudTest, DepthRangeDropsFarPixels) {
  const TabletopFrame& f = CleanFrame();
  DepthToCloudOptions o;
  o.max_depth_m = 2.0;  // the floor is farther
  absl::StatusOr<DepthToCloudResult> all = DepthToCloud(f.frame), near = DepthToCloud(f.frame, o);
  ASSERT_TRUE(all.ok() && near.ok());
  EXPECT_GT(near->num_out_of_range, 1000);
  EXPECT_EQ(near->num_points() + near->num_out_of_range, all->num_points());
  o.min_depth_m = 3.0;
  EXPECT_EQ(DepthToCloud(f.frame, o).status().code(), absl::StatusCode::kInvalidArgument);
}

// Every kind of bad frame is a caller error.
TEST(DepthToCloudTest, BadFramesAreInvalidArgument) {
  const DepthFrame good = CleanFrame().frame;
  ASSERT_TRUE(ValidateFrame(good).ok());
  auto expect_bad = [](const DepthFrame& f, const char* what) {
    EXPECT_EQ(DepthToCloud(f).status().code(), absl::StatusCode::kInvalidArgument) << what;
  };
  DepthFrame f = good;
  f.depth_m[1234] = std::numeric_limits<float>::quiet_NaN();
  expect_bad(f, "NaN depth");
  f = good;
  f.depth_m[77] = std::numeric_limits<float>::infinity();
  expect_bad(f, "infinite depth");
  f = good;
  f.depth_m[5] = -0.5f;
  expect_bad(f, "negative depth");
  f = good;
  f.depth_m.clear();
  expect_bad(f, "empty image");
  f = good;
  f.depth_m.pop_back();
  expect_bad(f, "image one value short");
  f = good;
  f.intrinsics.width = 320;
  expect_bad(f, "intrinsics of another size");
  f = good;
  f.intrinsics.width = 0;
  expect_bad(f, "zero width");
  f = good;
  f.intrinsics.fx = 0;
  expect_bad(f, "zero focal length");
  f = good;
  f.intrinsics.cy = std::numeric_limits<double>::quiet_NaN();
  expect_bad(f, "NaN principal point");
  f = good;
  f.depth_raw.assign(good.depth_m.size(), 1000);
  expect_bad(f, "two images");
  f = good;
  f.depth_m.clear();
  f.depth_raw.assign(good.depth_m.size(), 1000);
  f.depth_scale_m = 0;
  expect_bad(f, "zero depth scale");
  f = good;
  f.X_BC.linear() *= 1.5;
  expect_bad(f, "X_BC scaled");
  f = good;
  f.X_BC.matrix()(0, 1) += 0.2;
  expect_bad(f, "X_BC sheared");
  f = good;
  f.X_BC.translation().x() = std::numeric_limits<double>::quiet_NaN();
  expect_bad(f, "X_BC NaN translation");
  f = good;
  f.q[3] = std::numeric_limits<double>::infinity();
  expect_bad(f, "infinite q");
}

}  // namespace
}  // namespace scn::perception
