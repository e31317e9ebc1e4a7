// Surface normals on a small box as a camera in front and above sees it:
// the top and the front side, 3 mm apart. At the default 1.5 cm the side's
// normals lean toward the top (its points are in their neighbourhoods);
// the edge-aware refinement keeps each face's own.
#include "core/perception/normals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace scn::perception {
namespace {

// A 6 x 4 x 2 cm box on z = 0: its top (z = 0.02) and its front side
// (x = 0.03, normal +x), a grid of 3 mm. Rows: top first, then side.
PointCloud TopAndSide(int64_t* top_rows) {
  std::vector<Vec3> pts;
  for (double x = -0.03; x <= 0.03 + 1e-9; x += 0.003)
    for (double y = -0.02; y <= 0.02 + 1e-9; y += 0.003) pts.emplace_back(x, y, 0.02);
  *top_rows = static_cast<int64_t>(pts.size());
  for (double z = 0.0; z < 0.02 - 1e-9; z += 0.003)
    for (double y = -0.02; y <= 0.02 + 1e-9; y += 0.003) pts.emplace_back(0.03, y, z);
  PointCloud cloud(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) cloud.row(i) = pts[i].cast<float>().transpose();
  return cloud;
}

// The largest angle (degrees) between the side's normals and +x, over the
// side's points at least 4 mm below the edge and 6 mm inside the sides.
double WorstSideAngle(const PointCloud& cloud, const PointCloud& normals, int64_t top_rows) {
  double worst = 0;
  for (int64_t i = top_rows; i < cloud.rows(); ++i) {
    if (cloud(i, 2) > 0.016 || std::abs(cloud(i, 1)) > 0.014) continue;
    const double c = std::clamp(static_cast<double>(normals(i, 0)), -1.0, 1.0);
    worst = std::max(worst, std::acos(c) * 180 / M_PI);
  }
  return worst;
}

TEST(NormalsTest, EdgeAwareRefinementKeepsASmallFacesOwnNormal) {
  int64_t top_rows = 0;
  const PointCloud cloud = TopAndSide(&top_rows);
  const Vec3 camera(0.8, 0.0, 0.6);
  auto plain = EstimateNormals(cloud, camera);
  ASSERT_TRUE(plain.ok()) << plain.status();
  NormalOptions refined_options;
  refined_options.refine_passes = 2;
  auto refined = EstimateNormals(cloud, camera, refined_options);
  ASSERT_TRUE(refined.ok()) << refined.status();
  const double plain_worst = WorstSideAngle(cloud, plain->normals_B, top_rows);
  const double refined_worst = WorstSideAngle(cloud, refined->normals_B, top_rows);
  EXPECT_GT(plain_worst, 20.0);  // the failure the refinement is for
  EXPECT_LT(refined_worst, 5.0);
  // The top's interior stays up, and every normal faces the camera.
  for (int64_t i = 0; i < cloud.rows(); ++i) {
    const Vec3 n = refined->normals_B.row(i).transpose().cast<double>();
    EXPECT_NEAR(n.norm(), 1.0, 1e-5);
    EXPECT_GE(n.dot(camera - cloud.row(i).transpose().cast<double>()), 0.0);
    if (i < top_rows && std::abs(cloud(i, 0)) < 0.02) EXPECT_GT(n.z(), 0.99) << i;
  }
}

TEST(NormalsTest, BadRefinementOptionsAreRefused) {
  int64_t top_rows = 0;
  const PointCloud cloud = TopAndSide(&top_rows);
  NormalOptions o;
  o.refine_passes = -1;
  EXPECT_FALSE(EstimateNormals(cloud, Vec3(1, 0, 1), o).ok());
  o.refine_passes = 1;
  o.refine_angle_deg = 95;
  EXPECT_FALSE(EstimateNormals(cloud, Vec3(1, 0, 1), o).ok());
  o.refine_angle_deg = 30;
  o.seed_radius_m = 0;
  EXPECT_FALSE(EstimateNormals(cloud, Vec3(1, 0, 1), o).ok());
}

}  // namespace
}  // namespace scn::perception
