#include "core/planning/configuration_scorer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"

namespace scn::planning {
namespace {

// Test double: a pose collides (probability 1) when its translation lies at
// x > 0 in the model frame M; it records the last scene cloud it encoded.
class HalfSpaceChecker : public CollisionChecker {
 public:
  CheckerCapabilities capabilities() const override {
    CheckerCapabilities c;
    c.name = "half-space";
    c.default_threshold = 0.4;
    return c;
  }
  mutable std::vector<float> last_scene_M;

 protected:
  struct Enc : SceneEncoding, ObjectEncoding {
    size_t bytes() const override { return 1; }
  };
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud,
                                                                     int64_t n) const override {
    last_scene_M.assign(cloud, cloud + 3 * n);
    return std::make_shared<Enc>();
  }
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float*,
                                                                       int64_t) const override {
    return std::make_shared<Enc>();
  }
  absl::Status DoScorePoses(const SceneEncoding&, const ObjectEncoding&, const float* poses,
                            int64_t n, float* p, uint8_t* oov) const override {
    for (int64_t i = 0; i < n; ++i) {
      p[i] = poses[12 * i + 9] > 0 ? 1.f : 0.f;
      oov[i] = 0;
    }
    return absl::OkStatus();
  }
};

struct Fixture {
  std::shared_ptr<HalfSpaceChecker> checker = std::make_shared<HalfSpaceChecker>();
  std::shared_ptr<const RobotCollisionChecker> robot;
  Fixture() {
    auto r = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(), 16);
    EXPECT_TRUE(r.ok());
    robot = *std::move(r);
  }
};

TEST(InProcessScorerTest, FramesAndBatches) {
  Fixture f;
  const Pose X_MB(Eigen::Translation3d(-0.55, 0.2, 0.0));
  InProcessScorer scorer(f.robot, X_MB);
  EXPECT_DOUBLE_EQ(scorer.threshold(), 0.4);
  const std::vector<double> home(panda::kInitialConfiguration, panda::kInitialConfiguration + 7);
  ConfigurationQuery query;
  query.joints = home.data();
  query.num_configs = 1;
  RobotResult result;
  EXPECT_EQ(scorer.ScoreConfigurations(query, &result).code(),
            absl::StatusCode::kFailedPrecondition);

  // The scene goes to the checker in M: p_M = X_MB * p_B.
  const std::vector<float> scene_B = {0.5f, 0.f, 0.1f, 0.6f, -0.1f, 0.f};
  ASSERT_TRUE(scorer.SetScene(scene_B.data(), 2).ok());
  ASSERT_EQ(f.checker->last_scene_M.size(), 6u);
  EXPECT_NEAR(f.checker->last_scene_M[0], -0.05f, 1e-6);
  EXPECT_NEAR(f.checker->last_scene_M[1], 0.2f, 1e-6);
  EXPECT_NEAR(f.checker->last_scene_M[4], 0.1f, 1e-6);

  // Object poses X_BO become X_MO: x_B 0.5 is x_M -0.05 (free), 0.6 is 0.05.
  auto object = scorer.AddObject(scene_B.data(), 2);
  ASSERT_TRUE(object.ok());
  std::vector<float> poses(24);
  PoseToRow12(Pose(Eigen::Translation3d(0.5, 0, 0.1)), &poses[0]);
  PoseToRow12(Pose(Eigen::Translation3d(0.6, 0, 0.1)), &poses[12]);
  float p[2];
  uint8_t oov[2];
  ASSERT_TRUE(scorer.ScoreObjectPoses(*object, poses.data(), 2, p, oov).ok());
  EXPECT_EQ(p[0], 0.f);
  EXPECT_EQ(p[1], 1.f);
  EXPECT_EQ(scorer.ScoreObjectPoses(ObjectHandle{"other"}, poses.data(), 2, p, oov).code(),
            absl::StatusCode::kNotFound);

  // Configurations: the arm at home reaches x_B > 0.55 with no link, so it
  // is free with the base at x_M = -0.55 and collides with the base at +0.5.
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &result).ok());
  ASSERT_EQ(result.probabilities.size(), 1u);
  EXPECT_EQ(result.probabilities[0], 0.f);
  EXPECT_EQ(result.within_limits[0], 1);
  InProcessScorer shifted(f.robot, Pose(Eigen::Translation3d(0.5, 0, 0)));
  ASSERT_TRUE(shifted.SetScene(scene_B.data(), 2).ok());
  ASSERT_TRUE(shifted.ScoreConfigurations(query, &result).ok());
  EXPECT_EQ(result.probabilities[0], 1.f);
  EXPECT_EQ(result.num_links, 0);
  // Link probabilities on request: one per link, the largest the answer.
  query.return_links = true;
  ASSERT_TRUE(shifted.ScoreConfigurations(query, &result).ok());
  ASSERT_GT(result.num_links, 0);
  ASSERT_EQ(result.link_probabilities.size(), static_cast<size_t>(result.num_links));
  EXPECT_EQ(*std::max_element(result.link_probabilities.begin(), result.link_probabilities.end()),
            result.probabilities[0]);
  query.return_links = false;

  // A held object rides along in the hand: put at x_B = 1.0 it collides,
  // at x_B = 0.3 it does not.
  const Pose X_BH = panda::ForwardKinematics(
      Eigen::Map<const panda::JointVector>(home.data()))[static_cast<int>(panda::Frame::kHand)];
  query.held = *object;
  query.X_HO = X_BH.inverse() * Pose(Eigen::Translation3d(1.0, 0, 0.3));
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &result).ok());
  EXPECT_EQ(result.probabilities[0], 1.f);
  query.X_HO = X_BH.inverse() * Pose(Eigen::Translation3d(0.3, 0, 0.3));
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &result).ok());
  EXPECT_EQ(result.probabilities[0], 0.f);
  query.held = ObjectHandle{"missing"};
  EXPECT_EQ(scorer.ScoreConfigurations(query, &result).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(result.probabilities.size(), 1u);  // unchanged on error
  EXPECT_FALSE(scorer.SetScene(nullptr, 0).ok());
  EXPECT_TRUE(scorer.ReleaseObject(*object).ok());
  EXPECT_EQ(scorer.ReleaseObject(*object).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(scorer.ScoreObjectPoses(*object, poses.data(), 2, p, oov).code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace scn::planning
