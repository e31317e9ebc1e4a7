#include "core/baselines/sdf_checker.h"

#include <gtest/gtest.h>

#include "tests/baselines/test_scene.h"

namespace scn::baselines {
namespace {

using testing::GetTestScene;

template <typename Checker>
std::unique_ptr<Checker> Make(int threads) {
  McSdfOptions o;
  o.threads = threads;
  auto c = Checker::Create(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return *std::move(c);
}

template <typename Checker>
void CheckTestScene(const char* name) {
  const auto& s = GetTestScene();
  auto checker = Make<Checker>(1);
  auto checker3 = Make<Checker>(3);
  EXPECT_EQ(checker->capabilities().name, name);
  EXPECT_TRUE(checker->capabilities().probabilistic);
  auto scene = checker->EncodeScene(s.scene_cloud_M.data(), s.scene_cloud_M.rows());
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto object = checker->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
  ASSERT_TRUE(object.ok()) << object.status();
  EXPECT_LT((*object)->centroid_O.norm(), 0.003);
  const std::vector<float> p = testing::ExpectTestPoses(*checker, **scene, **object);
  // Graded: deep inside is near 1, 5 cm clear is near 0.
  EXPECT_GT(p[0], 0.8f);
  EXPECT_LT(p[1], 0.1f);
  testing::ExpectBadPosesRejected(*checker, **scene, **object);
  const std::vector<float> r =
      testing::ExpectThreadsAgree(*checker, *checker3, **scene, **object, 300);
  int above = 0;
  for (float x : r) above += x > 0.5f;
  EXPECT_GT(above, 0);
  EXPECT_LT(above, 300);
}

TEST(McSdfSceneCheckerTest, TestScene) { CheckTestScene<McSdfSceneChecker>("mc-sdf-scene"); }

TEST(McSdfObjectCheckerTest, TestScene) { CheckTestScene<McSdfObjectChecker>("mc-sdf-object"); }

TEST(McSdfCheckerTest, RejectsBadOptionsAndForeignEncodings) {
  McSdfOptions o;
  o.max_object_points = 0;
  EXPECT_EQ(McSdfSceneChecker::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = McSdfOptions();
  o.object_field.pitch = -1;
  EXPECT_EQ(McSdfObjectChecker::Create(o).status().code(), absl::StatusCode::kInvalidArgument);

  const auto& s = GetTestScene();
  auto a = Make<McSdfSceneChecker>(1);
  auto b = Make<McSdfObjectChecker>(1);
  auto scene = a->EncodeScene(s.scene_cloud_M.data(), s.scene_cloud_M.rows());
  auto object = b->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  const std::vector<float> rows = testing::PoseRows(testing::TestPoses());
  float p;
  uint8_t f;
  EXPECT_EQ(a->ScorePoses(**scene, **object, rows.data(), 1, &p, &f).code(),
            absl::StatusCode::kInvalidArgument);
  // A scene cloud with no point inside the volume.
  const float far[3] = {5.f, 5.f, 5.f};
  EXPECT_EQ(a->EncodeScene(far, 1).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::baselines
