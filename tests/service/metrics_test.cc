#include "server/metrics.h"

#include <gtest/gtest.h>

namespace scn::service {
namespace {

bool Has(const std::string& text, const std::string& line) {
  return text.find(line) != std::string::npos;
}

TEST(Metrics, CountersGaugesCallbacksInTextFormat) {
  ServiceMetrics m;
  m.Counter("scn_x_total", "x things", {{"code", "OK"}}).Increment();
  m.Counter("scn_x_total", "x things", {{"code", "OK"}}).Increment(2);
  m.Counter("scn_x_total", "x things", {{"code", "NOT_FOUND"}}).Increment();
  m.Gauge("scn_g", "a gauge").Set(2.5);
  m.AddCallback("scn_cb", "read at scrape", prometheus::MetricType::Gauge, [] { return 7.0; });
  m.AddCallback("scn_cb_total", "counted elsewhere", prometheus::MetricType::Counter,
                [] { return 3.0; });
  const std::string t = m.Render();
  EXPECT_TRUE(Has(t, "# HELP scn_x_total x things\n# TYPE scn_x_total counter\n")) << t;
  EXPECT_TRUE(Has(t, "scn_x_total{code=\"OK\"} 3\n")) << t;
  EXPECT_TRUE(Has(t, "scn_x_total{code=\"NOT_FOUND\"} 1\n")) << t;
  EXPECT_TRUE(Has(t, "scn_g 2.5\n")) << t;
  EXPECT_TRUE(Has(t, "# TYPE scn_cb gauge\nscn_cb 7\n")) << t;
  EXPECT_TRUE(Has(t, "# TYPE scn_cb_total counter\nscn_cb_total 3\n")) << t;
}

TEST(Metrics, HistogramBucketsAreCumulative) {
  ServiceMetrics m;
  prometheus::Histogram& h = m.Histogram("scn_h", "latency", {0.1, 1, 10}, {{"rpc", "Q"}});
  for (double v : {0.05, 0.5, 0.5, 5.0, 50.0}) h.Observe(v);
  // The same child again, whatever bounds are passed.
  EXPECT_EQ(&m.Histogram("scn_h", "latency", {1}, {{"rpc", "Q"}}), &h);
  const std::string t = m.Render();
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"0.1\"} 1\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"1\"} 3\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"10\"} 4\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_bucket{rpc=\"Q\",le=\"+Inf\"} 5\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_count{rpc=\"Q\"} 5\n")) << t;
  EXPECT_TRUE(Has(t, "scn_h_sum{rpc=\"Q\"} 56.05")) << t;
}

TEST(Metrics, LabelValuesAreEscaped) {
  ServiceMetrics m;
  m.Counter("scn_e_total", "escapes", {{"a", "x\"y\\z\n"}}).Increment();
  EXPECT_TRUE(Has(m.Render(), "scn_e_total{a=\"x\\\"y\\\\z\\n\"} 1")) << m.Render();
}

TEST(Metrics, LatencyBucketsAscend) {
  const std::vector<double> b = LatencyBuckets();
  ASSERT_FALSE(b.empty());
  for (size_t i = 1; i < b.size(); ++i) EXPECT_LT(b[i - 1], b[i]);
  EXPECT_EQ(ExponentialBuckets(1, 2, 4), (std::vector<double>{1, 2, 4, 8}));
}

}  // namespace
}  // namespace scn::service
