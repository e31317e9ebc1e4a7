#include "core/training/evaluate.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/plot.h"
#include "core/common/progress.h"
#include "core/common/status.h"
#include "core/common/stopwatch.h"

namespace scn {
namespace {

using Json = nlohmann::ordered_json;

Json MetricsJson(const BinaryMetrics& m) {
  return Json{{"threshold", m.threshold},
              {"count", m.count},
              {"positives", m.positives},
              {"tp", m.tp},
              {"fp", m.fp},
              {"tn", m.tn},
              {"fn", m.fn},
              {"accuracy", m.accuracy},
              {"precision", m.precision},
              {"recall", m.recall},
              {"f1", m.f1}};
}

}  // namespace

void SummarizePredictions(EvalReport* r) {
  std::vector<float> scores;
  std::vector<uint8_t> labels;
  scores.reserve(r->predictions.size());
  labels.reserve(r->predictions.size());
  r->queries = static_cast<int64_t>(r->predictions.size());
  r->out_of_volume = r->out_of_volume_collisions = 0;
  for (const auto& p : r->predictions) {
    if (!p.in_volume) {
      r->out_of_volume++;
      r->out_of_volume_collisions += p.label != 0;
      continue;
    }
    scores.push_back(p.probability);
    labels.push_back(p.label);
  }
  const int64_t n = static_cast<int64_t>(scores.size());
  r->metrics = ComputeBinaryMetrics(scores.data(), labels.data(), n, r->threshold);
  r->by_threshold = MetricsAtThresholds(scores.data(), labels.data(), n, DefaultThresholdGrid());
  r->pr_curve = PrecisionRecallCurve(scores.data(), labels.data(), n);
}

absl::StatusOr<EvalReport> EvaluateModel(const CollisionNet& model, PairSource& source,
                                         const EvalOptions& options) {
  EvalReport r;
  r.threshold = options.threshold >= 0 ? options.threshold : model.config().default_threshold;
  SCN_RETURN_IF_ERROR(source.Rewind());
  const int64_t size = source.size();
  int64_t total = size < 0 ? options.max_pairs : size;
  if (options.max_pairs >= 0 && total >= 0) total = std::min(total, options.max_pairs);
  if (total < 0) {
    return absl::InvalidArgumentError("an endless source needs a pair limit for evaluation");
  }
  ProgressBar bar(total, "eval", options.progress);
  std::vector<float> prob;
  std::vector<uint8_t> in_volume;
  for (int64_t i = 0; i < total; ++i) {
    auto pair = source.Next();
    if (!pair.ok()) {
      if (IsEndOfData(pair.status())) break;
      return pair.status();
    }
    const int64_t n = pair->poses.rows();
    if (static_cast<int64_t>(pair->labels.size()) != n) {
      return absl::InvalidArgumentError(
          absl::StrCat("pair ", pair->pair_index, ": poses and labels differ in count"));
    }
    prob.resize(n);
    in_volume.resize(n);
    const Stopwatch predict;
    SCN_RETURN_IF_ERROR(model.Predict(pair->scene_cloud_M, pair->object_cloud_Q, pair->poses,
                                      prob.data(), in_volume.data()));
    r.seconds += predict.ElapsedSeconds();
    for (int64_t q = 0; q < n; ++q) {
      r.predictions.push_back({static_cast<int64_t>(pair->pair_index), static_cast<int32_t>(q),
                               prob[q], pair->labels[q], in_volume[q]});
    }
    r.pairs++;
    bar.Advance();
  }
  bar.Finish();
  if (r.pairs == 0) return absl::FailedPreconditionError("the evaluation data holds no pairs");
  SummarizePredictions(&r);
  r.us_per_query = r.queries > 0 ? 1e6 * r.seconds / r.queries : 0;
  return r;
}

std::string EvalReportJson(const EvalReport& r) {
  Json j;
  j["model"] = r.model;
  j["pairs"] = r.pairs;
  j["queries"] = r.queries;
  j["scored_queries"] = r.queries - r.out_of_volume;
  j["out_of_volume"] = r.out_of_volume;
  j["out_of_volume_collisions"] = r.out_of_volume_collisions;
  j["threshold"] = r.threshold;
  Json m = MetricsJson(r.metrics);
  const double ap = r.metrics.average_precision;
  m["average_precision"] = std::isfinite(ap) ? Json(ap) : Json();
  j["metrics"] = m;
  Json table = Json::array();
  for (const auto& t : r.by_threshold) table.push_back(MetricsJson(t));
  j["by_threshold"] = table;
  j["seconds"] = r.seconds;
  j["us_per_query"] = r.us_per_query;
  return j.dump(2);
}

absl::Status WritePredictionsCsv(const std::string& path, const EvalReport& r) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return absl::PermissionDeniedError(absl::StrCat("cannot write ", path));
  std::fprintf(f, "pair,query,probability,label,in_volume\n");
  for (const auto& p : r.predictions) {
    if (p.in_volume) {
      std::fprintf(f, "%lld,%d,%.6f,%d,1\n", static_cast<long long>(p.pair), p.query, p.probability,
                   p.label);
    } else {
      std::fprintf(f, "%lld,%d,nan,%d,0\n", static_cast<long long>(p.pair), p.query, p.label);
    }
  }
  if (std::fclose(f) != 0) return absl::ResourceExhaustedError(absl::StrCat("writing ", path));
  return absl::OkStatus();
}

absl::Status WritePrCurvePng(const std::string& path, const EvalReport& r) {
  PlotSeries pr;
  pr.name = absl::StrCat("AP ", std::isfinite(r.metrics.average_precision)
                                    ? absl::StrFormat("%.4f", r.metrics.average_precision)
                                    : std::string("n/a"));
  // Start at recall 0 with the first precision, as is customary.
  if (!r.pr_curve.empty()) {
    pr.x.push_back(0.0);
    pr.y.push_back(r.pr_curve.front().precision);
  }
  for (const auto& p : r.pr_curve) {
    pr.x.push_back(p.recall);
    pr.y.push_back(p.precision);
  }
  PlotSeries op;
  op.name = absl::StrFormat("threshold %.2f", r.threshold);
  op.x = {r.metrics.recall};
  op.y = {r.metrics.precision};
  op.markers = true;
  PlotOptions o;
  o.width = 640;
  o.height = 520;
  o.title = "Precision-recall";
  o.x_label = "recall";
  o.y_label = "precision";
  o.x_min = 0;
  o.x_max = 1;
  o.y_min = 0;
  o.y_max = 1.02;
  o.legend_position = LegendPosition::kBottomLeft;
  return WriteLinePlot(path, {pr, op}, o);
}

}  // namespace scn
