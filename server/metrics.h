// The service's Prometheus metrics on prometheus-cpp: one registry of
// counters, gauges and histograms with labels, plus values read at scrape
// time (cache statistics, queue depths) through a collectable of callbacks.
// Metric references handed out stay valid as long as the ServiceMetrics.
// Thread-safe: updates are lock-free in prometheus-cpp; finding or creating
// a labelled child takes the family's mutex.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/metric_type.h"
#include "prometheus/registry.h"

namespace scn::service {

using Labels = std::map<std::string, std::string>;

// Bucket helpers.
std::vector<double> ExponentialBuckets(double start, double factor, int count);
// 10 us .. ~10 s, for latencies in seconds.
std::vector<double> LatencyBuckets();

// Values read when /metrics is scraped.
class ScrapeCallbacks : public prometheus::Collectable {
 public:
  void Add(const std::string& name, const std::string& help, prometheus::MetricType type,
           std::function<double()> read);
  std::vector<prometheus::MetricFamily> Collect() const override;

 private:
  struct Entry {
    std::string name, help;
    prometheus::MetricType type;
    std::function<double()> read;
  };
  mutable std::mutex mu_;
  std::vector<Entry> entries_;
};

class ServiceMetrics {
 public:
  ServiceMetrics();

  // The metric with `labels` in family `name`, created on first use.
  prometheus::Counter& Counter(const std::string& name, const std::string& help,
                               const Labels& labels = {});
  prometheus::Gauge& Gauge(const std::string& name, const std::string& help,
                           const Labels& labels = {});
  // `bounds`: ascending upper bucket bounds (+Inf implicit); used when the
  // child is created.
  prometheus::Histogram& Histogram(const std::string& name, const std::string& help,
                                   const std::vector<double>& bounds, const Labels& labels = {});
  // A counter or gauge read at scrape time.
  void AddCallback(const std::string& name, const std::string& help, prometheus::MetricType type,
                   std::function<double()> read);

  // Everything, in the Prometheus text format (what /metrics serves).
  std::string Render() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  std::shared_ptr<ScrapeCallbacks> callbacks_;
};

}  // namespace scn::service
