#include "tests/baselines/test_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/random.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/mesh_properties.h"
#include "core/world/shapes.h"

namespace scn::baselines::testing {
namespace {

// A jittered grid of points on the rectangle origin + u * a + v * b,
// (u, v) in [0, 1]^2, about `spacing` apart.
void AddRectangle(const Vec3& origin, const Vec3& a, const Vec3& b, double spacing, Rng& rng,
                  std::vector<Vec3>* out, bool skip_under_box = false) {
  const int nu = std::max(1, static_cast<int>(a.norm() / spacing));
  const int nv = std::max(1, static_cast<int>(b.norm() / spacing));
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = (i + rng.Uniform(0.1, 0.9)) / nu, v = (j + rng.Uniform(0.1, 0.9)) / nv;
      const Vec3 p = origin + u * a + v * b;
      if (skip_under_box && std::abs(p.x()) < 0.05 && std::abs(p.y()) < 0.05) continue;
      out->push_back(p);
    }
}

PointCloud ToCloud(const std::vector<Vec3>& points) {
  PointCloud c(static_cast<int64_t>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) c.row(i) = points[i].cast<float>().transpose();
  return c;
}

TestScene Make() {
  TestScene s;
  Rng rng(7);
  std::vector<Vec3> pts;
  // Table: ~8 mm apart, as dense as a dataset cloud over the table.
  AddRectangle(Vec3(-0.5, -0.8, 0), Vec3(1.0, 0, 0), Vec3(0, 1.6, 0), 0.008, rng, &pts, true);
  // Box: top and four sides, 5 mm apart.
  const double h = 0.05, top = 0.1;
  AddRectangle(Vec3(-h, -h, top), Vec3(2 * h, 0, 0), Vec3(0, 2 * h, 0), 0.005, rng, &pts);
  AddRectangle(Vec3(-h, -h, 0), Vec3(2 * h, 0, 0), Vec3(0, 0, top), 0.005, rng, &pts);
  AddRectangle(Vec3(-h, h, 0), Vec3(2 * h, 0, 0), Vec3(0, 0, top), 0.005, rng, &pts);
  AddRectangle(Vec3(-h, -h, 0), Vec3(0, 2 * h, 0), Vec3(0, 0, top), 0.005, rng, &pts);
  AddRectangle(Vec3(h, -h, 0), Vec3(0, 2 * h, 0), Vec3(0, 0, top), 0.005, rng, &pts);
  s.scene_cloud_M = ToCloud(pts);
  s.box_mesh_M = MakeBoxMesh(Vec3(0.1, 0.1, 0.1));
  s.box_mesh_M.vertices.col(2).array() += 0.05;
  s.object_mesh_O = MakeBoxMesh(Vec3(0.04, 0.04, 0.04));
  s.object_cloud_O = SampleSurfacePoints(s.object_mesh_O, 1024, 11);
  return s;
}

}  // namespace

Pose At(double x, double y, double z, double yaw, double roll) {
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(roll, Vec3::UnitX()))
                   .toRotationMatrix();
  X.translation() = Vec3(x, y, z);
  return X;
}

const TestScene& GetTestScene() {
  static const TestScene* scene = new TestScene(Make());
  return *scene;
}

std::vector<NamedPose> TestPoses() {
  return {
      {"inside the box", At(0, 0, 0.05), Expect::kCollides},
      {"5 cm above the box top", At(0, 0, 0.17), Expect::kFree},
      {"out of the volume", At(0.7, 0, 0.1), Expect::kOutOfVolume},
      {"through the box top, tilted", At(0.01, -0.01, 0.1, 0.5, 0.35), Expect::kCollides},
      {"into the table", At(0.3, 0.4, 0.0, 0.2), Expect::kCollides},
      {"above the table", At(0.3, 0.4, 0.12, 0.7), Expect::kFree},
      {"5 cm beside the box", At(0.12, 0, 0.05), Expect::kFree},
  };
}

std::vector<float> PoseRows(const std::vector<NamedPose>& poses) {
  std::vector<float> rows(12 * poses.size());
  for (size_t i = 0; i < poses.size(); ++i) PoseToRow12(poses[i].X_MO, &rows[12 * i]);
  return rows;
}

std::vector<float> RandomPoseRows(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> rows(12 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Pose X = At(rng.Uniform(-0.45, 0.45), rng.Uniform(-0.75, 0.75), rng.Uniform(-0.02, 0.25),
                      rng.Uniform(-M_PI, M_PI), rng.Uniform(-0.5, 0.5));
    PoseToRow12(X, &rows[12 * static_cast<size_t>(i)]);
  }
  return rows;
}

std::vector<float> ExpectTestPoses(const CollisionChecker& checker, const SceneEncoding& scene,
                                   const ObjectEncoding& object) {
  return ExpectPoses(checker, scene, object, TestPoses());
}

std::vector<float> ExpectPoses(const CollisionChecker& checker, const SceneEncoding& scene,
                               const ObjectEncoding& object, const std::vector<NamedPose>& poses) {
  const std::vector<float> rows = PoseRows(poses);
  std::vector<float> p(poses.size(), -1.f);
  std::vector<uint8_t> oov(poses.size(), 7);
  const absl::Status st = checker.ScorePoses(
      scene, object, rows.data(), static_cast<int64_t>(poses.size()), p.data(), oov.data());
  EXPECT_TRUE(st.ok()) << st;
  const std::string name = checker.capabilities().name;
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_GE(p[i], 0.f) << name << ": " << poses[i].name;
    EXPECT_LE(p[i], 1.f) << name << ": " << poses[i].name;
    switch (poses[i].expect) {
      case Expect::kCollides:
        EXPECT_EQ(oov[i], 0) << name << ": " << poses[i].name;
        EXPECT_GT(p[i], 0.5f) << name << ": " << poses[i].name;
        break;
      case Expect::kFree:
        EXPECT_EQ(oov[i], 0) << name << ": " << poses[i].name;
        EXPECT_LE(p[i], 0.5f) << name << ": " << poses[i].name;
        break;
      case Expect::kOutOfVolume:
        EXPECT_EQ(oov[i], 1) << name << ": " << poses[i].name;
        EXPECT_EQ(p[i], 0.f) << name << ": " << poses[i].name;
        break;
    }
  }
  return p;
}

void ExpectBadPosesRejected(const CollisionChecker& checker, const SceneEncoding& scene,
                            const ObjectEncoding& object) {
  std::vector<float> rows = PoseRows(TestPoses());
  float p[2] = {-1.f, -1.f};
  uint8_t oov[2] = {7, 7};
  std::vector<float> nan_rows(rows.begin(), rows.begin() + 24);
  nan_rows[12 + 10] = std::numeric_limits<float>::quiet_NaN();
  absl::Status st = checker.ScorePoses(scene, object, nan_rows.data(), 2, p, oov);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  std::vector<float> skew(rows.begin(), rows.begin() + 24);
  skew[12 + 0] = 1.5f;  // row 1: R00 no longer orthonormal
  st = checker.ScorePoses(scene, object, skew.data(), 2, p, oov);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  // No output written.
  EXPECT_EQ(p[0], -1.f);
  EXPECT_EQ(oov[0], 7);
}

std::vector<float> ExpectThreadsAgree(const CollisionChecker& one, const CollisionChecker& three,
                                      const SceneEncoding& scene, const ObjectEncoding& object,
                                      int n) {
  const std::vector<float> rows = RandomPoseRows(n, 3);
  std::vector<float> p1(n), p3(n);
  std::vector<uint8_t> f1(n), f3(n);
  EXPECT_TRUE(one.ScorePoses(scene, object, rows.data(), n, p1.data(), f1.data()).ok());
  EXPECT_TRUE(three.ScorePoses(scene, object, rows.data(), n, p3.data(), f3.data()).ok());
  EXPECT_EQ(p1, p3);
  EXPECT_EQ(f1, f3);
  return p1;
}

::testing::AssertionResult AtGridEdgeMidpoints(const TriangleMesh& mesh, const Vec3& origin,
                                               double pitch) {
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3 f = (mesh.vertices.row(v).transpose() - origin) / pitch;
    int halves = 0;
    for (int a = 0; a < 3; ++a) {
      const double frac = f[a] - std::floor(f[a]);
      if (std::abs(frac - 0.5) < 1e-6) {
        ++halves;
      } else if (std::min(frac, 1 - frac) > 1e-6) {
        return ::testing::AssertionFailure() << "vertex " << v << " is off the grid edges";
      }
    }
    if (halves != 1) return ::testing::AssertionFailure() << "vertex " << v << " not a midpoint";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace scn::baselines::testing
