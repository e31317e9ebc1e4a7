#include "core/robot/link_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/geometry/mesh_io.h"
#include "core/geometry/mesh_properties.h"
#include "core/robot/kinematics.h"

namespace scn::panda {
namespace {

const std::string kAssets = std::string(SCN_SHARED_DIR) + "/assets/franka_panda";

TEST(LinkGeometryTest, CapsuleTriangulationIsClosedAndOnSurface) {
  const Capsule c{Vec3(0.1, -0.2, 0.3), Vec3(0.2, 0.1, 0.25), 0.05};
  const TriangleMesh mesh = TriangulateCapsule(c, 32);
  const double length = (c.p1_L - c.p0_L).norm();
  const double exact =
      M_PI * c.radius * c.radius * length + 4.0 / 3.0 * M_PI * std::pow(c.radius, 3);
  const double volume = ComputeVolume(mesh);
  EXPECT_GT(volume, 0.96 * exact);  // outward faces, inscribed polygon
  EXPECT_LT(volume, exact);
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) {
    EXPECT_NEAR(SignedDistance(c, mesh.vertices.row(i).transpose()), 0.0, 1e-12);
  }
  // Every edge is shared by exactly two faces: a closed surface.
  std::map<std::pair<int, int>, int> edges;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2);
}

TEST(LinkGeometryTest, BoxTriangulationAndDistance) {
  Box box;
  box.X_LBx = Pose(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  box.X_LBx.translation() = Vec3(0, 0.01, 0.02);
  box.size = Vec3(0.02, 0.04, 0.06);
  EXPECT_NEAR(ComputeVolume(TriangulateBox(box)), 0.02 * 0.04 * 0.06, 1e-15);
  EXPECT_NEAR(SignedDistance(box, box.X_LBx * Vec3(0, 0, 0)), -0.01, 1e-15);
  EXPECT_NEAR(SignedDistance(box, box.X_LBx * Vec3(0.05, 0, 0)), 0.04, 1e-15);
  EXPECT_NEAR(SignedDistance(box, box.X_LBx * Vec3(0.01 + 0.003, 0.02 + 0.004, 0)), 0.005, 1e-15);
}

TEST(LinkGeometryTest, BuiltInModelHasEveryLink) {
  const LinkCollisionModel model = LinkCollisionModel::BuiltIn();
  EXPECT_FALSE(model.from_meshes());
  for (int l = 0; l < kNumLinks; ++l) {
    const LinkShape& s = model.shape(Link(l));
    EXPECT_EQ(s.link, Link(l));
    EXPECT_TRUE(s.has_primitives()) << LinkName(Link(l));
    EXPECT_FALSE(s.mesh_L.empty());
    EXPECT_EQ(s.source, "built-in");
  }
  EXPECT_EQ(model.shape(Link::kLeftFinger).boxes.size(), static_cast<size_t>(kNumFingerBoxes));
  // The grasp pad centre is inside the finger.
  EXPECT_LT(model.shape(Link::kLeftFinger).PrimitiveSignedDistance(Vec3(0, 0.00758, 0.04525)), 0);
}

// The built-in primitives contain the shared collision meshes: every vertex
// within 1 cm of (in practice at most 1 mm outside) its link's shape.
TEST(LinkGeometryTest, BuiltInContainsSharedMeshVertices) {
  const LinkCollisionModel model = LinkCollisionModel::BuiltIn();
  for (int l = 0; l <= int(Link::kHand); ++l) {
    const std::string path = kAssets + "/collision/" + LinkName(Link(l)) + ".stl";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes missing: " << path;
    const auto mesh = LoadStl(path);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    ASSERT_GT(mesh->num_vertices(), 0);
    double worst = -1e9;
    for (int64_t i = 0; i < mesh->num_vertices(); ++i) {
      worst = std::max(
          worst, model.shape(Link(l)).PrimitiveSignedDistance(mesh->vertices.row(i).transpose()));
    }
    EXPECT_LT(worst, 0.01) << LinkName(Link(l));
    EXPECT_LT(worst, 0.0015) << LinkName(Link(l)) << " (fitted tolerance)";
  }
}

TEST(LinkGeometryTest, LoadsMeshDirectory) {
  if (!std::filesystem::exists(kAssets + "/collision/link0.stl"))
    GTEST_SKIP() << "no shared meshes";
  const auto model = LinkCollisionModel::LoadMeshDirectory(kAssets);  // finds collision/
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_TRUE(model->from_meshes());
  for (int l = 0; l <= int(Link::kHand); ++l) {
    const LinkShape& s = model->shape(Link(l));
    EXPECT_FALSE(s.has_primitives());
    EXPECT_FALSE(s.mesh_L.empty());
    EXPECT_NE(s.source.find(std::string("collision/") + LinkName(Link(l)) + ".stl"),
              std::string::npos);
  }
  // No finger mesh in the shared assets: built-in finger boxes.
  EXPECT_TRUE(model->shape(Link::kRightFinger).has_primitives());
  // The directory itself works too.
  EXPECT_TRUE(LinkCollisionModel::LoadMeshDirectory(kAssets + "/collision").ok());
}

TEST(LinkGeometryTest, MeshDirectoryErrors) {
  EXPECT_EQ(LinkCollisionModel::LoadMeshDirectory("/nonexistent/dir").status().code(),
            absl::StatusCode::kNotFound);
  const std::string empty = ::testing::TempDir() + "/scn_empty_link_dir";
  std::filesystem::create_directories(empty);
  const auto status = LinkCollisionModel::LoadMeshDirectory(empty).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(status.message().find("link0"), std::string::npos);
}

TEST(LinkGeometryTest, PointCloudsAreDeterministicAndOnTheOuterSurface) {
  const LinkCollisionModel model = LinkCollisionModel::BuiltIn();
  const auto a = SampleLinkPointClouds(model, 1024, 7);
  const auto b = SampleLinkPointClouds(model, 1024, 7);
  const auto c = SampleLinkPointClouds(model, 1024, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  for (int k = 0; k < kNumLearnedLinks; ++k) {
    const LinkPointCloud& cloud = (*a)[k];
    EXPECT_EQ(cloud.link, kLearnedLinks[k]);
    ASSERT_EQ(cloud.points_L.rows(), 1024);
    EXPECT_EQ(cloud.points_L, (*b)[k].points_L);
    EXPECT_NE(cloud.points_L, (*c)[k].points_L);
    EXPECT_LT(
        (cloud.centroid_L - cloud.points_L.cast<double>().colwise().mean().transpose()).norm(),
        1e-9);
    const LinkShape& shape = model.shape(cloud.link);
    for (int64_t i = 0; i < cloud.points_L.rows(); ++i) {
      const double d =
          shape.PrimitiveSignedDistance(cloud.points_L.row(i).transpose().cast<double>());
      EXPECT_LE(d, 1e-6);
      EXPECT_GE(d, -0.0025);  // on the outer surface, not buried
    }
  }
  EXPECT_EQ((*a)[8].points_L, (*a)[9].points_L);  // both fingers share a shape
  EXPECT_EQ(SampleLinkPointClouds(model, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(LinkGeometryTest, MeshPointCloudsLieOnTheMesh) {
  if (!std::filesystem::exists(kAssets + "/collision/link0.stl"))
    GTEST_SKIP() << "no shared meshes";
  const auto model = LinkCollisionModel::LoadMeshDirectory(kAssets);
  ASSERT_TRUE(model.ok());
  const auto clouds = SampleLinkPointClouds(*model, 256, 1);
  ASSERT_TRUE(clouds.ok());
  for (int k = 0; k < 8; ++k) {  // link1..link7, hand
    const Aabb box = ComputeBounds(model->shape(kLearnedLinks[k]).mesh_L);
    for (int64_t i = 0; i < (*clouds)[k].points_L.rows(); ++i) {
      const Vec3 p = (*clouds)[k].points_L.row(i).transpose().cast<double>();
      EXPECT_TRUE((p.array() >= box.min.array() - 1e-6).all() &&
                  (p.array() <= box.max.array() + 1e-6).all());
    }
  }
}

TEST(LinkGeometryTest, QueryPosesUseTheCentroidFrame) {
  const auto clouds = SampleLinkPointClouds(LinkCollisionModel::BuiltIn(), 64, 0);
  ASSERT_TRUE(clouds.ok());
  const double q[2 * kNumJoints] = {0,       -0.785,  0,       -2.356,  0,      1.571,  0.785,
                                    -1.2215, -1.5416, -0.3666, -2.2358, 0.5335, 1.0491, -0.1469};
  std::vector<Pose> X_BF(2 * kNumFrames), X_BQ(2 * kNumLearnedLinks);
  ForwardKinematicsBatch(q, 2, 0.04, X_BF.data());
  LinkQueryPoses(X_BF.data(), 2, *clouds, X_BQ.data());
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < kNumLearnedLinks; ++k) {
      const Pose& X_BL = X_BF[i * kNumFrames + LinkFrameIndex(kLearnedLinks[k])];
      const Pose& X_BQk = X_BQ[i * kNumLearnedLinks + k];
      EXPECT_LT((X_BQk.translation() - X_BL * (*clouds)[k].centroid_L).norm(), 1e-12);
      EXPECT_LT((X_BQk.linear() - X_BL.linear()).norm(), 1e-15);
    }
  }
}

}  // namespace
}  // namespace scn::panda
