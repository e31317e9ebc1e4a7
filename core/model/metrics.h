// Binary classification metrics for collision predictions, shared by the
// learned model and the baselines. Torch-free.
//
// Conventions: label 1 = collision (the positive class); a score is the
// predicted collision probability; a query is predicted "collision" iff
// score > threshold (strictly). Undefined ratios (no positives, no
// predictions) are 0, except AP, which is NaN when there are no positives.
#pragma once

#include <cstdint>
#include <vector>

namespace scn {

struct BinaryMetrics {
  double threshold = 0.5;
  int64_t count = 0;
  int64_t positives = 0;  // label 1
  int64_t tp = 0, fp = 0, tn = 0, fn = 0;
  double accuracy = 0, precision = 0, recall = 0, f1 = 0;
  double average_precision = 0;  // threshold-free
};

// Average precision, exact: queries sorted by score, descending; AP is the
// mean over positives of the precision at that positive's rank. Tied scores
// form one block that is taken as a whole (every positive in the block gets
// the precision at the block's end), so the result does not depend on input
// order. NaN if there is no positive.
double AveragePrecision(const float* scores, const uint8_t* labels, int64_t n);

// Confusion counts and ratios at `threshold`, plus AP.
BinaryMetrics ComputeBinaryMetrics(const float* scores, const uint8_t* labels, int64_t n,
                                   double threshold);

// One point per distinct score (descending): precision and recall when
// predicting collision for every score >= that value.
struct PrPoint {
  double threshold;
  double precision;
  double recall;
};
std::vector<PrPoint> PrecisionRecallCurve(const float* scores, const uint8_t* labels, int64_t n);

// Accuracy, precision, recall and F1 at each of `thresholds`.
std::vector<BinaryMetrics> MetricsAtThresholds(const float* scores, const uint8_t* labels,
                                               int64_t n, const std::vector<double>& thresholds);

// 0.00, 0.05, ..., 1.00.
std::vector<double> DefaultThresholdGrid();

}  // namespace scn
