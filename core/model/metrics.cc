#include "core/model/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace scn {
namespace {

// Indices sorted by score descending; ties broken by index so the order is
// deterministic (the metrics themselves treat ties as blocks).
std::vector<int64_t> SortedByScore(const float* scores, int64_t n) {
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), int64_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [scores](int64_t a, int64_t b) { return scores[a] > scores[b]; });
  return order;
}

double Ratio(int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / b : 0.0; }

BinaryMetrics CountAt(const float* scores, const uint8_t* labels, int64_t n, double threshold) {
  BinaryMetrics m;
  m.threshold = threshold;
  m.count = n;
  for (int64_t i = 0; i < n; ++i) {
    const bool pred = scores[i] > threshold;
    const bool pos = labels[i] != 0;
    m.positives += pos;
    m.tp += pred && pos;
    m.fp += pred && !pos;
    m.tn += !pred && !pos;
    m.fn += !pred && pos;
  }
  m.accuracy = Ratio(m.tp + m.tn, n);
  m.precision = Ratio(m.tp, m.tp + m.fp);
  m.recall = Ratio(m.tp, m.tp + m.fn);
  m.f1 = (m.precision + m.recall) > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0;
  return m;
}

}  // namespace

double AveragePrecision(const float* scores, const uint8_t* labels, int64_t n) {
  const auto order = SortedByScore(scores, n);
  int64_t positives = 0;
  for (int64_t i = 0; i < n; ++i) positives += labels[i] != 0;
  if (positives == 0) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  int64_t tp = 0, seen = 0;
  for (int64_t i = 0; i < n;) {
    int64_t j = i, block_pos = 0;
    while (j < n && scores[order[j]] == scores[order[i]]) block_pos += labels[order[j++]] != 0;
    tp += block_pos;
    seen += j - i;
    sum += block_pos * (static_cast<double>(tp) / seen);
    i = j;
  }
  return sum / positives;
}

BinaryMetrics ComputeBinaryMetrics(const float* scores, const uint8_t* labels, int64_t n,
                                   double threshold) {
  BinaryMetrics m = CountAt(scores, labels, n, threshold);
  m.average_precision = AveragePrecision(scores, labels, n);
  return m;
}

std::vector<PrPoint> PrecisionRecallCurve(const float* scores, const uint8_t* labels, int64_t n) {
  const auto order = SortedByScore(scores, n);
  int64_t positives = 0;
  for (int64_t i = 0; i < n; ++i) positives += labels[i] != 0;
  std::vector<PrPoint> curve;
  int64_t tp = 0, seen = 0;
  for (int64_t i = 0; i < n;) {
    int64_t j = i;
    while (j < n && scores[order[j]] == scores[order[i]]) tp += labels[order[j++]] != 0;
    seen += j - i;
    curve.push_back({scores[order[i]], Ratio(tp, seen), Ratio(tp, positives)});
    i = j;
  }
  return curve;
}

std::vector<BinaryMetrics> MetricsAtThresholds(const float* scores, const uint8_t* labels,
                                               int64_t n, const std::vector<double>& thresholds) {
  const double ap = AveragePrecision(scores, labels, n);
  std::vector<BinaryMetrics> out;
  out.reserve(thresholds.size());
  for (double t : thresholds) {
    BinaryMetrics m = CountAt(scores, labels, n, t);
    m.average_precision = ap;
    out.push_back(m);
  }
  return out;
}

std::vector<double> DefaultThresholdGrid() {
  std::vector<double> t;
  for (int i = 0; i <= 20; ++i) t.push_back(i * 0.05);
  return t;
}

}  // namespace scn
