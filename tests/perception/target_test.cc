#include "core/perception/target.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/random.h"
#include "core/perception/normals.h"
#include "core/perception/perceive.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

// Pointing at an object picks its cluster; the clouds split and centre right.
TEST(TargetTest, NearestClusterBecomesTheObjectCloud) {
  const TabletopFrame& f = testing::CleanFrame();
  PerceptionOptions o;
  for (size_t k = 0; k < f.objects.size(); ++k) {
    const Vec3 p_BO_true = f.X_WB.inverse() * f.X_WO[k].translation();
    o.target.near_point_B = p_BO_true;
    absl::StatusOr<PerceptionResult> r = Perceive(f.frame, testing::BuiltInLinks(), o);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->has_target);
    const TargetResult& t = r->target;
    // The chosen cluster's pixels are object k's.
    int64_t own = 0, total = 0;
    for (size_t p = 0; p < r->pixel_label.size(); ++p) {
      if (r->pixel_label[p] != t.cluster_index) continue;
      ++total;
      own += f.rendered.segment[p] == f.object_segment[k] ? 1 : 0;
    }
    EXPECT_GE(double(own), 0.99 * double(total)) << "object " << k;
    ASSERT_EQ(t.object_cloud_B.rows(), int64_t(r->clusters[t.cluster_index].index.size()));
    EXPECT_LT(t.object_cloud_O.colwise().mean().norm(), 1e-4);
    EXPECT_LT((t.object_cloud_B.colwise().mean().transpose().cast<double>() -
               t.X_BO.translation()).norm(), 1e-4);
    EXPECT_TRUE(t.X_BO.linear().isIdentity());
    // Scene: every other cluster, the table and the unclustered points.
    EXPECT_EQ(t.scene_cloud_B.rows(),
              r->num_object_points - t.object_cloud_B.rows() + r->num_table_points);
    // Normals: unit, towards the camera.
    ASSERT_EQ(t.normals_B.rows(), t.object_cloud_B.rows());
    const Vec3f eye = f.frame.X_BC.translation().cast<float>();
    for (int64_t i = 0; i < t.normals_B.rows(); ++i) {
      ASSERT_NEAR(t.normals_B.row(i).norm(), 1.0f, 1e-4f);
      ASSERT_GE(t.normals_B.row(i).dot(eye.transpose() - t.object_cloud_B.row(i)), 0.0f);
    }
  }
}

TEST(TargetTest, ByIndexAndErrors) {
  const TabletopFrame& f = testing::CleanFrame();
  PerceptionOptions o;
  o.target.cluster_index = 2;
  absl::StatusOr<PerceptionResult> r = Perceive(f.frame, testing::BuiltInLinks(), o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->target.cluster_index, 2);
  o.target.cluster_index = 99;
  EXPECT_EQ(Perceive(f.frame, testing::BuiltInLinks(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
  ClusterResult none;
  EXPECT_EQ(SelectTarget(PointCloud(0, 3), none, PointCloud(0, 3), Vec3::Zero()).status().code(),
            absl::StatusCode::kNotFound);
}

// A flat patch: normals along its normal, flipped to the viewpoint's side.
TEST(TargetTest, NormalsFaceTheViewpoint) {
  Rng rng(9);
  PointCloud patch(3000, 3);
  for (int i = 0; i < 3000; ++i) {
    patch.row(i) << float(rng.Uniform(-0.1, 0.1)), float(rng.Uniform(-0.1, 0.1)), 0.2f;
  }
  for (const double side : {1.0, -1.0}) {
    absl::StatusOr<NormalResult> r = EstimateNormals(patch, Vec3(0.3, 0.1, 0.2 + side));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->num_fallback, 0);
    for (int64_t i = 0; i < patch.rows(); ++i) ASSERT_NEAR(r->normals_B(i, 2), side, 1e-3);
  }
  NormalOptions k;
  k.k = 15;
  EXPECT_TRUE(EstimateNormals(patch, Vec3(0, 0, 1), k).ok());
  k.k = 0;
  k.radius_m = -1;
  EXPECT_EQ(EstimateNormals(patch, Vec3(0, 0, 1), k).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::perception
