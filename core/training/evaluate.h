// Evaluation of a collision model over a PairSource: per-query predictions,
// metrics at a threshold, accuracy vs threshold, PR curve, and their files
// (JSON summary, predictions CSV, PR curve PNG). Torch-free: the model is
// reached through CollisionNet, and the report helpers take plain vectors
// so baselines can reuse them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/metrics.h"
#include "core/training/collision_net.h"
#include "core/world/pair.h"

namespace scn {

struct QueryPrediction {
  int64_t pair = 0;       // PairSample::pair_index
  int32_t query = 0;      // row in the pair's poses
  float probability = 0;  // NaN when out of volume
  uint8_t label = 0;      // 1 = collision
  uint8_t in_volume = 1;
};

struct EvalReport {
  std::string model;  // description (path)
  double threshold = 0.45;
  std::vector<QueryPrediction> predictions;  // every query, in source order
  // Over in-volume queries only (out-of-volume ones are not scored).
  BinaryMetrics metrics;
  std::vector<BinaryMetrics> by_threshold;  // DefaultThresholdGrid()
  std::vector<PrPoint> pr_curve;
  int64_t pairs = 0;
  int64_t queries = 0;
  int64_t out_of_volume = 0;
  int64_t out_of_volume_collisions = 0;
  double seconds = 0;  // model time (Predict calls)
  double us_per_query = 0;
};

// Fills metrics, by_threshold and pr_curve from `predictions`.
void SummarizePredictions(EvalReport* report);

struct EvalOptions {
  double threshold = -1;   // < 0: the model's default
  int64_t max_pairs = -1;  // < 0: all
  bool progress = true;
};
absl::StatusOr<EvalReport> EvaluateModel(const CollisionNet& model, PairSource& source,
                                         const EvalOptions& options);

std::string EvalReportJson(const EvalReport& report);
// CSV: pair,query,probability,label,in_volume (probability "nan" when out of
// volume).
absl::Status WritePredictionsCsv(const std::string& path, const EvalReport& report);
absl::Status WritePrCurvePng(const std::string& path, const EvalReport& report);

}  // namespace scn
