#include "server/metrics.h"

#include <utility>

#include "prometheus/family.h"
#include "prometheus/metric_family.h"
#include "prometheus/text_serializer.h"

namespace scn::service {

std::vector<double> ExponentialBuckets(double start, double factor, int count) {
  std::vector<double> b;
  double v = start;
  for (int i = 0; i < count; ++i, v *= factor) b.push_back(v);
  return b;
}

std::vector<double> LatencyBuckets() {
  return {1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3,
          1e-2, 2.5e-2, 5e-2, 0.1,  0.25,   0.5,  1.0,  2.5,  10.0};
}

void ScrapeCallbacks::Add(const std::string& name, const std::string& help,
                          prometheus::MetricType type, std::function<double()> read) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.push_back({name, help, type, std::move(read)});
}

std::vector<prometheus::MetricFamily> ScrapeCallbacks::Collect() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<prometheus::MetricFamily> out;
  out.reserve(entries_.size());
  for (const Entry& e : entries_) {
    prometheus::MetricFamily f;
    f.name = e.name;
    f.help = e.help;
    f.type = e.type;
    prometheus::ClientMetric m;
    const double v = e.read();
    if (e.type == prometheus::MetricType::Counter)
      m.counter.value = v;
    else
      m.gauge.value = v;
    f.metric.push_back(std::move(m));
    out.push_back(std::move(f));
  }
  return out;
}

ServiceMetrics::ServiceMetrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      callbacks_(std::make_shared<ScrapeCallbacks>()) {}

prometheus::Counter& ServiceMetrics::Counter(const std::string& name, const std::string& help,
                                             const Labels& labels) {
  return prometheus::BuildCounter().Name(name).Help(help).Register(*registry_).Add(labels);
}

prometheus::Gauge& ServiceMetrics::Gauge(const std::string& name, const std::string& help,
                                         const Labels& labels) {
  return prometheus::BuildGauge().Name(name).Help(help).Register(*registry_).Add(labels);
}

prometheus::Histogram& ServiceMetrics::Histogram(const std::string& name, const std::string& help,
                                                 const std::vector<double>& bounds,
                                                 const Labels& labels) {
  return prometheus::BuildHistogram()
      .Name(name)
      .Help(help)
      .Register(*registry_)
      .Add(labels, prometheus::Histogram::BucketBoundaries(bounds));
}

void ServiceMetrics::AddCallback(const std::string& name, const std::string& help,
                                 prometheus::MetricType type, std::function<double()> read) {
  callbacks_->Add(name, help, type, std::move(read));
}

std::string ServiceMetrics::Render() const {
  std::vector<prometheus::MetricFamily> families = registry_->Collect();
  std::vector<prometheus::MetricFamily> more = callbacks_->Collect();
  families.insert(families.end(), std::make_move_iterator(more.begin()),
                  std::make_move_iterator(more.end()));
  return prometheus::TextSerializer().Serialize(families);
}


}  // namespace scn::service
