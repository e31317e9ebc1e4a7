#include "core/planning/timing_scorer.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

TEST(TimingScorerTest, ForwardsEveryCallAndCountsItsTimeAndItems) {
  testing::FakeScorer inner;
  inner.config_probability = [](const double* q, const ConfigurationQuery&) {
    return q[0] > 0 ? 0.9f : 0.1f;
  };
  TimingScorer timed(&inner);
  const std::vector<float> cloud(3 * 50, 0.1f);
  ASSERT_TRUE(timed.SetScene(cloud.data(), 50).ok());
  EXPECT_EQ(inner.scene_calls, 1);
  auto h = timed.AddObject(cloud.data(), 50);
  ASSERT_TRUE(h.ok());
  std::vector<double> q(2 * 7, 0.0);
  q[0] = 0.5;  // the first configuration collides
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 2;
  RobotResult r;
  ASSERT_TRUE(timed.ScoreConfigurations(query, &r).ok());
  ASSERT_EQ(r.probabilities.size(), 2u);
  EXPECT_FLOAT_EQ(r.probabilities[0], 0.9f);
  EXPECT_FLOAT_EQ(r.probabilities[1], 0.1f);
  std::vector<float> poses(12 * 3, 0.f);
  for (int i = 0; i < 3; ++i) poses[12 * i] = poses[12 * i + 4] = poses[12 * i + 8] = 1.f;
  std::vector<float> p(3);
  std::vector<uint8_t> oov(3);
  ASSERT_TRUE(timed.ScoreObjectPoses(*h, poses.data(), 3, p.data(), oov.data()).ok());
  // An error is forwarded and still counted: the wait happened.
  EXPECT_FALSE(timed.ReleaseObject(ObjectHandle{"unknown"}).ok());
  ASSERT_TRUE(timed.ReleaseObject(*h).ok());
  EXPECT_EQ(timed.totals(ScorerCall::kSetScene).calls, 1);
  EXPECT_EQ(timed.totals(ScorerCall::kSetScene).items, 50);
  EXPECT_EQ(timed.totals(ScorerCall::kConfigurations).items, 2);
  EXPECT_EQ(timed.totals(ScorerCall::kPoses).items, 3);
  EXPECT_EQ(timed.totals(ScorerCall::kReleaseObject).calls, 2);
  EXPECT_EQ(timed.totals(ScorerCall::kTrajectories).calls, 0);
  double sum = 0;
  for (int c = 0; c < kNumScorerCalls; ++c) {
    const ScorerCallTotals t = timed.totals(static_cast<ScorerCall>(c));
    EXPECT_GE(t.seconds, 0);
    sum += t.seconds;
    EXPECT_NE(std::string(ScorerCallName(static_cast<ScorerCall>(c))), "unknown");
  }
  EXPECT_DOUBLE_EQ(timed.total_seconds(), sum);
  EXPECT_GT(sum, 0);
  EXPECT_DOUBLE_EQ(timed.threshold(), inner.threshold());
}

}  // namespace
}  // namespace scn::planning
