// The one out-of-volume rule (core/geometry/pose_rows.h): every checker of
// the catalogue flags exactly the same poses at the faces of the model
// volume, float ulp by float ulp.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/baselines/mesh_checker.h"
#include "core/checkers/catalogue.h"
#include "core/geometry/pose_rows.h"
#include "scn_shipped_model.h"
#include "tests/baselines/test_scene.h"

namespace scn::checkers {
namespace {

// A cube of half-size 1/64 m sampled on a grid of binary fractions, so its
// centroid is exactly 0 however a checker sums it.
PointCloud SymmetricCube() {
  std::vector<Vec3> pts;
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {-1, 1})
      for (int u = -4; u <= 4; ++u)
        for (int v = -4; v <= 4; ++v) {
          Vec3 p;
          p[axis] = side * 4.0 / 256;
          p[(axis + 1) % 3] = u / 256.0;
          p[(axis + 2) % 3] = v / 256.0;
          pts.push_back(p);
        }
  PointCloud c(static_cast<int64_t>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) c.row(i) = pts[i].cast<float>().transpose();
  return c;
}

TEST(VolumeRule, CentroidInVolumeIsHalfOpenInFloat) {
  const Aabb v = ModelVolume();
  float row[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.1f};
  row[9] = -0.5f;  // exactly the lower face: in
  EXPECT_TRUE(CentroidInVolume(row, Vec3::Zero(), v));
  row[9] = 0.5f;  // exactly the upper face: out
  EXPECT_FALSE(CentroidInVolume(row, Vec3::Zero(), v));
  row[9] = std::nextafter(0.5f, 0.f);
  EXPECT_TRUE(CentroidInVolume(row, Vec3::Zero(), v));
  double t[3];
  row[9] = 3.f;
  EXPECT_FALSE(CentroidInVolume(row, Vec3::Zero(), v, t));
  EXPECT_EQ(t[0], 3.0);
  EXPECT_EQ(t[2], static_cast<double>(0.1f));
}

TEST(VolumeRule, EveryCheckerFlagsTheSameBoundaryPoses) {
  // Poses at, just below and just above each face of the volume (float
  // ulps), the other coordinates well inside.
  const Aabb vol = ModelVolume();
  std::vector<float> rows;
  std::vector<uint8_t> expected;
  for (int axis = 0; axis < 3; ++axis)
    for (const double face : {vol.min[axis], vol.max[axis]}) {
      const float f = static_cast<float>(face);
      for (const float t : {std::nextafter(f, -1e9f), f, std::nextafter(f, 1e9f)}) {
        float row[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.01f, -0.02f, 0.15f};
        row[9 + axis] = t;
        rows.insert(rows.end(), row, row + 12);
        const double td = t;
        expected.push_back(!(td >= vol.min[axis] && td < vol.max[axis]));
      }
    }
  const int64_t n = static_cast<int64_t>(expected.size());
  const PointCloud object = SymmetricCube();
  const auto& ts = baselines::testing::GetTestScene();
  const CheckerCatalogue& c = BuiltinCheckers();
  int checked = 0;
  for (const std::string& name : c.Names()) {
    ParamMap params;
    if (name == "learned") {
      const std::string model = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;
      if (!std::filesystem::exists(model)) continue;
      params["model"] = model;
    }
    auto created = c.Create(name, params);
    ASSERT_TRUE(created.ok()) << name << ": " << created.status();
    const CollisionChecker& checker = *created->checker;
    std::shared_ptr<const SceneEncoding> scene;
    std::shared_ptr<const ObjectEncoding> obj;
    if ((*c.Info(name))->input == CheckerInput::kMeshes) {
      const auto* gt = dynamic_cast<const baselines::GroundTruthChecker*>(&checker);
      ASSERT_NE(gt, nullptr);
      auto se = gt->EncodeSceneMeshes({ts.box_mesh_M}, 1.0, 1.6);
      auto oe = gt->EncodeObjectMesh(ts.object_mesh_O, Vec3::Zero());
      ASSERT_TRUE(se.ok() && oe.ok());
      scene = *se;
      obj = *oe;
    } else {
      auto se = checker.EncodeScene(ts.scene_cloud_M.data(), ts.scene_cloud_M.rows());
      auto oe = checker.EncodeObject(object.data(), object.rows());
      ASSERT_TRUE(se.ok() && oe.ok()) << name << se.status() << oe.status();
      ASSERT_EQ((*oe)->centroid_O, Vec3::Zero()) << name;
      scene = *se;
      obj = *oe;
    }
    std::vector<float> p(n);
    std::vector<uint8_t> oov(n);
    ASSERT_TRUE(checker.ScorePoses(*scene, *obj, rows.data(), n, p.data(), oov.data()).ok())
        << name;
    for (int64_t i = 0; i < n; ++i) {
      EXPECT_EQ(oov[i], expected[i]) << name << " pose " << i << " axis " << i / 6 << " t "
                                     << rows[12 * i + 9 + i / 6];
      if (oov[i]) {
        EXPECT_EQ(p[i], 0.f) << name;
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

}  // namespace
}  // namespace scn::checkers
