#include "server/metrics.h"

#include <gtest/gtest.h>

namespace scn::service {
namespace {

bool Has(const std::string& text, const std::string& line) {
  return text.find(line) != std::string::npos;
}

TEST(Metrics, CountersGaugesCallbacksInTextFormat) {
  MetricsRegistry r;
  r.GetCounter("scn_x_total", "x things", {{"code", "OK"}})->Inc();
  r.GetCounter("scn_x_total", "x things", {{"code", "OK"}})->Inc(2);
  r.GetCounter("scn_x_total", "x things", {{"code", "NOT_FOUND"}})->Inc();
  r.GetGauge("scn_g", "a gauge")->Set(2.5);
  r.AddCallback("scn_cb", "read at scrape", "gauge", [] { return 7.0; });
  const std::string t = r.Render();
  EXPECT_TRUE(Has(t, "# HELP scn_x_total x things\n# TYPE scn_x_total counter\n")) << t;
  EXPECT_TRUE(Has(t, "scn_x_total{code=\"OK\"} 3\n")) << t;
  EXPECT_TRUE(Has(t, "scn_x_total{code=\"NOT_FOUND\"} 1\n")) << t;
  EXPECT_TRUE(Has(t, "scn_g 2.5\n")) << t;
  EXPECT_TRUE(Has(t, "# TYPE scn_cb gauge\nscn_cb 7\n")) << t;
}

TEST(Metrics, HistogramBucketsAreCumulative) {
  MetricsRegistry r;
  Histogram* h = r.GetHistogram("scn_h", "latency", {0.1, 1, 10}, {{"rpc", "Q"}});
  for (double v : {0.05, 0.5, 0.5, 5.0, 50.0}) h->Observe(v);
  const std::string t = r.Render();
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"0.1\"} 1\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"1\"} 3\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"10\"} 4\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"+Inf\"} 5\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_count{rpc=\"Q\"} 5\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_sum{rpc=\"Q\"} 56.05\n")) << t;
}

TEST(Metrics, LabelValuesAreEscaped) {
  EXPECT_EQ(RenderLabels({{"a", "x\"y\\z\n"}}), "{a=\"x\\\"y\\\\z\\n\"}");
  EXPECT_EQ(RenderLabels({}), "");
}

}  // namespace
}  // namespace scn::service
