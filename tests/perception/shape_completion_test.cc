// Shape completion: the hidden faces of a box seen from one side come back
// where they are, with outward normals; degenerate clouds give nothing.
#include "core/perception/shape_completion.h"

#include <gtest/gtest.h>

#include <vector>

namespace scn::perception {
namespace {

// A 6 x 4 x 5 cm box on the table z = 0, centred at (0.3, 0.1): what a
// camera on the -x side sees (the top and the -x face), 2 mm apart.
PointCloud VisibleBoxSide() {
  std::vector<Vec3> p;
  for (double x = 0.27; x <= 0.33 + 1e-9; x += 0.002)
    for (double y = 0.08; y <= 0.12 + 1e-9; y += 0.002) p.emplace_back(x, y, 0.05);
  for (double y = 0.08; y <= 0.12 + 1e-9; y += 0.002)
    for (double z = 0.0; z < 0.05; z += 0.002) p.emplace_back(0.27, y, z);
  PointCloud out(p.size(), 3);
  for (size_t i = 0; i < p.size(); ++i) out.row(i) = p[i].cast<float>().transpose();
  return out;
}

TEST(ShapeCompletionTest, InfersTheHiddenFacesOfABoxWithOutwardNormals) {
  const auto surface = CompleteOnTable(VisibleBoxSide(), Plane{});
  ASSERT_TRUE(surface.ok()) << surface.status();
  ASSERT_GT(surface->points_B.rows(), 100);
  EXPECT_NEAR(surface->height_m, 0.05, 1e-6);
  EXPECT_EQ(surface->num_layers, 5);
  int far_face = 0, bottom = 0;
  for (Eigen::Index i = 0; i < surface->points_B.rows(); ++i) {
    const Vec3 p = surface->points_B.row(i).cast<double>().transpose();
    const Vec3 n = surface->normals_B.row(i).cast<double>().transpose();
    EXPECT_NEAR(n.norm(), 1.0, 1e-5);
    // Every inferred point lies on the box's surface ...
    const bool on_x = std::abs(p.x() - 0.27) < 1e-4 || std::abs(p.x() - 0.33) < 1e-4;
    const bool on_y = std::abs(p.y() - 0.08) < 1e-4 || std::abs(p.y() - 0.12) < 1e-4;
    const bool on_z = std::abs(p.z()) < 1e-6;
    ASSERT_TRUE(on_x || on_y || on_z) << p.transpose();
    EXPECT_GE(p.z(), -1e-6);
    EXPECT_LE(p.z(), 0.05 + 1e-6);
    // ... with its normal pointing away from the box's centre.
    const Vec3 out_dir = p - Vec3(0.3, 0.1, 0.025);
    EXPECT_GT(n.dot(out_dir), 0) << p.transpose() << " n " << n.transpose();
    if (std::abs(p.x() - 0.33) < 1e-4 && !on_z) {
      ++far_face;
      EXPECT_NEAR(n.x(), 1.0, 1e-5);
    }
    if (on_z) {
      ++bottom;
      EXPECT_NEAR(n.z(), -1.0, 1e-5);
    }
  }
  EXPECT_GT(far_face, 50);  // the face the camera never saw: 4 x 5 cm at 4 mm
  EXPECT_GT(bottom, 50);
}

TEST(ShapeCompletionTest, WithoutWallsOnlyTheBottomIsFilled) {
  ShapeCompletionOptions o;
  o.walls = false;
  const auto surface = CompleteOnTable(VisibleBoxSide(), Plane{}, o);
  ASSERT_TRUE(surface.ok()) << surface.status();
  ASSERT_GT(surface->points_B.rows(), 50);
  EXPECT_EQ(surface->num_layers, 0);
  for (Eigen::Index i = 0; i < surface->points_B.rows(); ++i) {
    EXPECT_NEAR(surface->points_B(i, 2), 0, 1e-6);
    EXPECT_NEAR(surface->normals_B(i, 2), -1, 1e-6);
  }
}

TEST(ShapeCompletionTest, CrossSectionsShrinkUpward) {
  // A wide base (z < 2 cm) under a narrow neck: the upper layers' walls
  // stay at the neck.
  std::vector<Vec3> p;
  for (double x = -0.04; x <= 0.04; x += 0.004)
    for (double y = -0.04; y <= 0.04; y += 0.004) p.emplace_back(x, y, 0.02);
  for (double x = -0.01; x <= 0.01; x += 0.002)
    for (double y = -0.01; y <= 0.01; y += 0.002) p.emplace_back(x, y, 0.08);
  PointCloud cloud(p.size(), 3);
  for (size_t i = 0; i < p.size(); ++i) cloud.row(i) = p[i].cast<float>().transpose();
  const auto surface = CompleteOnTable(cloud, Plane{});
  ASSERT_TRUE(surface.ok());
  for (Eigen::Index i = 0; i < surface->points_B.rows(); ++i) {
    const Vec3 q = surface->points_B.row(i).cast<double>().transpose();
    if (q.z() > 0.021) EXPECT_LE(q.head<2>().cwiseAbs().maxCoeff(), 0.0101) << q.transpose();
  }
}

TEST(ShapeCompletionTest, DegenerateAndBadInput) {
  PointCloud two(2, 3);
  two << 0, 0, 0.01, 0.01, 0, 0.01;
  auto none = CompleteOnTable(two, Plane{});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->points_B.rows(), 0);
  PointCloud line(3, 3);
  line << 0, 0, 0.01, 0.01, 0, 0.02, 0.02, 0, 0.03;
  auto flat = CompleteOnTable(line, Plane{});
  ASSERT_TRUE(flat.ok());
  EXPECT_EQ(flat->points_B.rows(), 0);

  PointCloud nan = VisibleBoxSide();
  nan(3, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(CompleteOnTable(nan, Plane{}).status().code(), absl::StatusCode::kInvalidArgument);
  Plane tilted;
  tilted.normal_B = Vec3(0, 0, 2);
  EXPECT_FALSE(CompleteOnTable(VisibleBoxSide(), tilted).ok());
  ShapeCompletionOptions bad;
  bad.spacing_m = 0;
  EXPECT_FALSE(CompleteOnTable(VisibleBoxSide(), Plane{}, bad).ok());
}

TEST(ShapeCompletionTest, BudgetCoarsensTheSpacing) {
  ShapeCompletionOptions o;
  o.max_points = 300;
  const auto surface = CompleteOnTable(VisibleBoxSide(), Plane{}, o);
  ASSERT_TRUE(surface.ok());
  EXPECT_LE(surface->points_B.rows(), 450);  // the estimate is approximate
  EXPECT_GT(surface->points_B.rows(), 100);
}

}  // namespace
}  // namespace scn::perception
