#include "core/benchmarks/trajectory_benchmark.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/plot.h"
#include "core/common/progress.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/common/stopwatch.h"
#include "core/geometry/mesh_properties.h"
#include "core/model/metrics.h"
#include "core/world/queries.h"

namespace scn::benchmarks {
namespace {

using Clock = SteadyClock;

// X_MQ rows [t, qw, qx, qy, qz] -> checker rows [R row-major | t].
std::vector<float> ToRows12(const PoseArray& poses) {
  std::vector<float> rows(12 * poses.rows());
  for (int64_t i = 0; i < poses.rows(); ++i) PoseToRow12(PoseFromRow(poses, i), rows.data() + 12 * i);
  return rows;
}

// n rows drawn uniformly with replacement (the reference's np.random.choice).
PointCloud DrawWithReplacement(const PointCloud& cloud, int n, uint64_t seed) {
  PointCloud out(cloud.rows() == 0 ? 0 : n, 3);
  Rng rng(seed);
  for (int64_t i = 0; i < out.rows(); ++i) out.row(i) = cloud.row(rng.UniformInt(0, cloud.rows() - 1));
  return out;
}

struct Accumulator {
  std::vector<double> us_per_query, score_us_per_query, encode_ms;
  std::vector<float> probabilities;
  int64_t disagreements = 0;
};

void MeanStd(const std::vector<double>& v, double* mean, double* std_dev) {
  double s = 0, s2 = 0;
  for (double x : v) s += x;
  *mean = v.empty() ? 0 : s / v.size();
  for (double x : v) s2 += (x - *mean) * (x - *mean);
  *std_dev = v.size() > 1 ? std::sqrt(s2 / (v.size() - 1)) : 0;
}

}  // namespace

absl::StatusOr<TrajectoryResult> RunTrajectoryBenchmark(PairSource& source, int64_t max_pairs,
                                                        const std::vector<TrajectoryMethod>& methods,
                                                        const TrajectoryOptions& options) {
  for (const TrajectoryMethod& m : methods) {
    if (!m.checker) return absl::InvalidArgumentError(absl::StrCat(m.name, ": no checker"));
    const bool needs_meshes =
        m.scene == SceneInput::kTrueMeshes || m.object == ObjectInput::kTrueMesh;
    if (needs_meshes && !m.meshes)
      return absl::InvalidArgumentError(absl::StrCat(m.name, ": true-mesh input without encoder"));
  }
  if (methods.empty()) return absl::InvalidArgumentError("no methods");
  int64_t total = source.size() < 0 ? max_pairs : source.size();
  if (max_pairs >= 0 && total > max_pairs) total = max_pairs;
  if (total < 0) return absl::InvalidArgumentError("an endless source needs max_pairs");

  TrajectoryResult result;
  std::vector<Accumulator> acc(methods.size());
  ProgressBar bar(total, "trajectory benchmark", options.progress);
  std::vector<std::vector<float>> probs(methods.size());
  std::vector<std::vector<uint8_t>> oov(methods.size());
  for (int64_t p = 0; p < total; ++p) {
    auto next = source.Next();
    if (!next.ok()) {
      if (IsEndOfData(next.status())) break;
      return next.status();
    }
    const PairSample& pair = *next;
    const int64_t n = pair.poses.rows();
    if (n == 0) continue;
    const std::vector<float> rows = ToRows12(pair.poses);
    PointCloud full_Q, sparse_M;
    for (size_t k = 0; k < methods.size(); ++k) {
      const TrajectoryMethod& m = methods[k];
      if (m.scene == SceneInput::kSparseCloud && sparse_M.rows() == 0)
        sparse_M = DrawWithReplacement(pair.scene_cloud_M, options.sparse_scene_points,
                                       options.seed + pair.pair_index);
      if (m.object == ObjectInput::kFullCloud && full_Q.rows() == 0)
        full_Q = SampleSurfacePoints(pair.object_mesh_Q, options.full_object_points,
                                     options.seed + pair.pair_index);
      if (m.scene == SceneInput::kTrueMeshes && pair.scene_meshes_M.empty() &&
          pair.num_scene_objects > 0)
        return absl::FailedPreconditionError(absl::StrCat(
            m.name, " needs the scene meshes: generate the data with --store-scene-meshes"));

      const Clock::time_point t0 = Clock::now();
      const PointCloud& cloud_M = m.scene == SceneInput::kSparseCloud ? sparse_M : pair.scene_cloud_M;
      absl::StatusOr<std::shared_ptr<const SceneEncoding>> scene =
          m.scene == SceneInput::kTrueMeshes ? m.meshes->EncodeScene(pair)
                                             : m.checker->EncodeScene(cloud_M.data(), cloud_M.rows());
      if (!scene.ok()) return scene.status();
      absl::StatusOr<std::shared_ptr<const ObjectEncoding>> object;
      switch (m.object) {
        case ObjectInput::kObservedCloud:
          object = m.checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
          break;
        case ObjectInput::kFullCloud:
          object = m.checker->EncodeObject(full_Q.data(), full_Q.rows());
          break;
        case ObjectInput::kTrueMesh:
          object = m.meshes->EncodeObject(pair);
          break;
      }
      if (!object.ok()) return object.status();
      const double encode_s = SecondsSince(t0);
      probs[k].resize(n);
      oov[k].resize(n);
      const Clock::time_point t1 = Clock::now();
      SCN_RETURN_IF_ERROR(
          m.checker->ScorePoses(**scene, **object, rows.data(), n, probs[k].data(), oov[k].data()));
      const double score_s = SecondsSince(t1);
      acc[k].encode_ms.push_back(1e3 * encode_s);
      acc[k].us_per_query.push_back(1e6 * (encode_s + score_s) / n);
      acc[k].score_us_per_query.push_back(1e6 * score_s / n);
    }
    // Keep the queries every method could score.
    for (int64_t i = 0; i < n; ++i) {
      bool in = true;
      for (size_t k = 0; k < methods.size(); ++k) in = in && !oov[k][i];
      if (!in) {
        ++result.excluded_queries;
        continue;
      }
      result.labels.push_back(pair.labels[i]);
      for (size_t k = 0; k < methods.size(); ++k) {
        acc[k].probabilities.push_back(probs[k][i]);
        if (methods[k].reference &&
            (probs[k][i] > methods[k].checker->capabilities().default_threshold) !=
                (pair.labels[i] != 0))
          ++acc[k].disagreements;
      }
    }
    ++result.pairs;
    bar.Advance();
  }
  bar.Finish();

  result.queries = static_cast<int64_t>(result.labels.size());
  int64_t positives = 0;
  for (uint8_t l : result.labels) positives += l != 0;
  result.positive_fraction = result.queries ? double(positives) / result.queries : 0;
  for (size_t k = 0; k < methods.size(); ++k) {
    MethodResult r;
    r.name = methods[k].name;
    r.checker = methods[k].checker->capabilities().name;
    r.threshold = methods[k].checker->capabilities().default_threshold;
    r.probabilistic = methods[k].checker->capabilities().probabilistic;
    r.queries = result.queries;
    const BinaryMetrics bm = ComputeBinaryMetrics(acc[k].probabilities.data(),
                                                  result.labels.data(), result.queries, r.threshold);
    r.accuracy = bm.accuracy;
    r.precision = bm.precision;
    r.recall = bm.recall;
    r.f1 = bm.f1;
    r.average_precision = bm.average_precision;
    MeanStd(acc[k].us_per_query, &r.us_per_query_mean, &r.us_per_query_std);
    MeanStd(acc[k].score_us_per_query, &r.score_us_per_query_mean, &r.score_us_per_query_std);
    double unused;
    MeanStd(acc[k].encode_ms, &r.encode_ms_mean, &unused);
    r.reference = methods[k].reference;
    r.label_disagreements = acc[k].disagreements;
    r.probabilities = std::move(acc[k].probabilities);
    result.methods.push_back(std::move(r));
  }
  return result;
}

namespace {
std::string FormatUs(double us) {
  return us >= 1000 ? absl::StrFormat("%.2f ms", us / 1000) : absl::StrFormat("%.2f us", us);
}
}  // namespace

std::string TrajectoryMarkdown(const TrajectoryResult& result, const std::string& speed_reference) {
  const MethodResult* ref = nullptr;
  for (const MethodResult& m : result.methods)
    if (m.name == speed_reference) ref = &m;
  std::string md = absl::StrFormat(
      "%d pairs, %d queries scored (%d excluded: outside some method's volume), %.1f%% in "
      "collision.\n\n",
      result.pairs, result.queries, result.excluded_queries, 100 * result.positive_fraction);
  md += "| method | accuracy | AP | precision | recall | time / query (mean +- std) | score only |";
  if (ref) md += absl::StrCat(" vs ", ref->name, " |");
  md += "\n| --- | --- | --- | --- | --- | --- | --- |";
  if (ref) md += " --- |";
  md += "\n";
  for (const MethodResult& m : result.methods) {
    md += absl::StrFormat("| %s | %.1f%% | %.3f | %.1f%% | %.1f%% | %s +- %s | %s |", m.name,
                          100 * m.accuracy, m.average_precision, 100 * m.precision,
                          100 * m.recall, FormatUs(m.us_per_query_mean),
                          FormatUs(m.us_per_query_std), FormatUs(m.score_us_per_query_mean));
    if (ref)
      md += absl::StrFormat(" %.1fx |", m.us_per_query_mean > 0
                                            ? ref->us_per_query_mean / m.us_per_query_mean
                                            : 0.0);
    md += "\n";
  }
  return md;
}

std::string TrajectoryJson(const TrajectoryResult& result) {
  nlohmann::json j;
  j["pairs"] = result.pairs;
  j["queries"] = result.queries;
  j["excluded_queries"] = result.excluded_queries;
  j["positive_fraction"] = result.positive_fraction;
  for (const MethodResult& m : result.methods) {
    nlohmann::json r{{"name", m.name},
                     {"checker", m.checker},
                     {"threshold", m.threshold},
                     {"probabilistic", m.probabilistic},
                     {"accuracy", m.accuracy},
                     {"average_precision", m.average_precision},
                     {"precision", m.precision},
                     {"recall", m.recall},
                     {"f1", m.f1},
                     {"us_per_query_mean", m.us_per_query_mean},
                     {"us_per_query_std", m.us_per_query_std},
                     {"score_us_per_query_mean", m.score_us_per_query_mean},
                     {"score_us_per_query_std", m.score_us_per_query_std},
                     {"encode_ms_mean", m.encode_ms_mean}};
    if (m.reference)
      r["label_disagreements"] = m.label_disagreements;
    j["methods"].push_back(r);
  }
  return j.dump(2) + "\n";
}

absl::Status WriteTrajectoryPrPlot(const TrajectoryResult& result, const std::string& path) {
  std::vector<PlotSeries> series;
  for (const MethodResult& m : result.methods) {
    PlotSeries s;
    s.name = absl::StrFormat("%s (AP %.3f)", m.name, m.average_precision);
    if (!m.probabilistic) {
      // 0 / 1 answers have one operating point; a "curve" would only join
      // it to the trivial end points.
      s.x.push_back(m.recall);
      s.y.push_back(m.precision);
      s.markers = true;
      s.name = absl::StrFormat("%s (P %.3f, R %.3f)", m.name, m.precision, m.recall);
      series.push_back(std::move(s));
      continue;
    }
    const std::vector<PrPoint> pr =
        PrecisionRecallCurve(m.probabilities.data(), result.labels.data(), result.queries);
    // Thin the curve to at most ~2000 points: the PNG cannot show more.
    const size_t step = std::max<size_t>(1, pr.size() / 2000);
    for (size_t i = 0; i < pr.size(); i += step) {
      s.x.push_back(pr[i].recall);
      s.y.push_back(pr[i].precision);
    }
    if (!pr.empty()) {
      s.x.push_back(pr.back().recall);
      s.y.push_back(pr.back().precision);
    }
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.title = absl::StrFormat("Trajectory benchmark: %d pairs, %d queries", result.pairs,
                            result.queries);
  o.x_label = "recall";
  o.y_label = "precision";
  o.x_min = 0;
  o.x_max = 1;
  o.y_min = 0.5;
  o.y_max = 1.01;
  return WriteLinePlot(path, series, o);
}

}  // namespace scn::benchmarks
