#include "planner/scene_tap.h"

#include <gtest/gtest.h>

#include <vector>

namespace scn::planner {
namespace {

// Counts what reaches it; answers nothing of substance.
class CountingScorer : public planning::ConfigurationScorer {
 public:
  absl::Status SetScene(const float*, int64_t n) override {
    if (n < 0) return absl::InvalidArgumentError("bad cloud");
    ++scenes;
    return absl::OkStatus();
  }
  absl::StatusOr<planning::ObjectHandle> AddObject(const float*, int64_t) override {
    ++objects;
    return planning::ObjectHandle{"o1"};
  }
  absl::Status ReleaseObject(const planning::ObjectHandle&) override {
    ++releases;
    return absl::OkStatus();
  }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery&,
                                   RobotResult*) const override {
    ++configurations;
    return absl::OkStatus();
  }
  absl::Status ScoreTrajectories(const planning::TrajectoryScoringQuery&,
                                 ::scn::TrajectoryResult*) const override {
    ++trajectories;
    return absl::OkStatus();
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle&, const float*, int64_t, float*,
                                uint8_t*) const override {
    ++poses;
    return absl::OkStatus();
  }
  double threshold() const override { return 0.4; }
  std::string threshold_source() const override { return "planner_threshold"; }

  int scenes = 0, objects = 0, releases = 0;
  mutable int configurations = 0, trajectories = 0, poses = 0;
};

TEST(SceneTapScorer, ForwardsEveryCallAndShowsAcceptedScenes) {
  CountingScorer inner;
  std::vector<int64_t> seen;
  SceneTapScorer tap(&inner, [&](const float*, int64_t n) { seen.push_back(n); });
  const std::vector<float> cloud(30, 0.5f);
  ASSERT_TRUE(tap.SetScene(cloud.data(), 10).ok());
  EXPECT_FALSE(tap.SetScene(cloud.data(), -1).ok());  // refused: not shown
  EXPECT_EQ(seen, std::vector<int64_t>{10});
  EXPECT_TRUE(tap.AddObject(cloud.data(), 10).ok());
  EXPECT_TRUE(tap.ReleaseObject({"o1"}).ok());
  RobotResult robot;
  EXPECT_TRUE(tap.ScoreConfigurations({}, &robot).ok());
  // The inner scorer's own trajectory query answers, not the default
  // that would ask ScoreConfigurations.
  ::scn::TrajectoryResult trajectories;
  EXPECT_TRUE(tap.ScoreTrajectories({}, &trajectories).ok());
  EXPECT_TRUE(tap.ScoreObjectPoses({"o1"}, nullptr, 0, nullptr, nullptr).ok());
  EXPECT_EQ(inner.scenes, 1);
  EXPECT_EQ(inner.objects, 1);
  EXPECT_EQ(inner.releases, 1);
  EXPECT_EQ(inner.configurations, 1);
  EXPECT_EQ(inner.trajectories, 1);
  EXPECT_EQ(inner.poses, 1);
  EXPECT_EQ(tap.threshold(), 0.4);
  EXPECT_EQ(tap.threshold_source(), "planner_threshold");
}

}  // namespace
}  // namespace scn::planner
