#include "core/model/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scn {
namespace {

TEST(MetricsTest, AveragePrecisionHandComputed) {
  // Ranked: 1 0 1 1 0 -> precision at the positives 1/1, 2/3, 3/4.
  const float s[] = {0.9f, 0.8f, 0.7f, 0.6f, 0.5f};
  const uint8_t l[] = {1, 0, 1, 1, 0};
  EXPECT_NEAR(AveragePrecision(s, l, 5), (1.0 + 2.0 / 3 + 3.0 / 4) / 3, 1e-12);
  // Input order does not matter.
  const float s2[] = {0.5f, 0.7f, 0.9f, 0.6f, 0.8f};
  const uint8_t l2[] = {0, 1, 1, 1, 0};
  EXPECT_NEAR(AveragePrecision(s2, l2, 5), (1.0 + 2.0 / 3 + 3.0 / 4) / 3, 1e-12);
}

TEST(MetricsTest, AveragePrecisionTiesAreOneBlock) {
  // 0.9:+ | {0.5:+, 0.5:-} | 0.1:+  -> 1, 2/3 (block end), 3/4.
  const float s[] = {0.9f, 0.5f, 0.5f, 0.1f};
  const uint8_t l[] = {1, 1, 0, 1};
  const double want = (1.0 + 2.0 / 3 + 3.0 / 4) / 3;
  EXPECT_NEAR(AveragePrecision(s, l, 4), want, 1e-12);
  const float s_swapped[] = {0.9f, 0.5f, 0.5f, 0.1f};
  const uint8_t l_swapped[] = {1, 0, 1, 1};
  EXPECT_NEAR(AveragePrecision(s_swapped, l_swapped, 4), want, 1e-12);
  // All tied: AP is the positive rate.
  const float t[] = {0.3f, 0.3f, 0.3f, 0.3f};
  EXPECT_NEAR(AveragePrecision(t, l, 4), 0.75, 1e-12);
}

TEST(MetricsTest, EdgeCases) {
  const float s[] = {0.2f, 0.8f};
  const uint8_t none[] = {0, 0};
  EXPECT_TRUE(std::isnan(AveragePrecision(s, none, 2)));
  const uint8_t all[] = {1, 1};
  EXPECT_DOUBLE_EQ(AveragePrecision(s, all, 2), 1.0);
  EXPECT_TRUE(std::isnan(AveragePrecision(s, all, 0)));
}

TEST(MetricsTest, ConfusionAtThreshold) {
  const float s[] = {0.9f, 0.45f, 0.46f, 0.1f, 0.7f, 0.2f};
  const uint8_t l[] = {1, 1, 0, 0, 1, 1};
  const BinaryMetrics m = ComputeBinaryMetrics(s, l, 6, 0.45);  // strictly greater
  EXPECT_EQ(m.tp, 2);
  EXPECT_EQ(m.fp, 1);
  EXPECT_EQ(m.tn, 1);
  EXPECT_EQ(m.fn, 2);
  EXPECT_EQ(m.positives, 4);
  EXPECT_DOUBLE_EQ(m.accuracy, 3.0 / 6);
  EXPECT_DOUBLE_EQ(m.precision, 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 4);
  EXPECT_NEAR(m.f1, 2 * (2.0 / 3) * 0.5 / (2.0 / 3 + 0.5), 1e-12);
  // No predicted positives: precision 0 by convention.
  const BinaryMetrics none = ComputeBinaryMetrics(s, l, 6, 0.95);
  EXPECT_EQ(none.precision, 0.0);
  EXPECT_EQ(none.recall, 0.0);
  EXPECT_EQ(none.f1, 0.0);
}

TEST(MetricsTest, PrCurveAndThresholdTable) {
  const float s[] = {0.9f, 0.8f, 0.8f, 0.3f};
  const uint8_t l[] = {1, 0, 1, 0};
  const auto curve = PrecisionRecallCurve(s, l, 4);
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_FLOAT_EQ(curve[0].threshold, 0.9f);
  EXPECT_DOUBLE_EQ(curve[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(curve[0].recall, 0.5);
  EXPECT_DOUBLE_EQ(curve[1].precision, 2.0 / 3);
  EXPECT_DOUBLE_EQ(curve[1].recall, 1.0);
  EXPECT_DOUBLE_EQ(curve[2].precision, 0.5);
  const auto grid = DefaultThresholdGrid();
  ASSERT_EQ(grid.size(), 21u);
  const auto table = MetricsAtThresholds(s, l, 4, grid);
  ASSERT_EQ(table.size(), grid.size());
  EXPECT_DOUBLE_EQ(table[0].accuracy, 0.5);    // everything "collision"
  EXPECT_DOUBLE_EQ(table[20].accuracy, 0.5);   // nothing
  EXPECT_DOUBLE_EQ(table[17].accuracy, 0.75);  // 0.85: only 0.9 predicted
}

}  // namespace
}  // namespace scn
