// How well a checker answered the planner's own questions: the labelled
// recordings of `scn_bench_rearrange --record-queries DIR`
// (DIR/<method>/scene-<k>/{questions.scnq,labels.scnq}, query_log.h) scored
// per method and question kind against their ground-truth labels
// (query_labels.h), with the metrics of core/model/metrics.h.
//
// An item is one recorded object pose or robot configuration with a label.
// A configuration collides when any of its links does (the labels file's
// per-link labels; the recorded answer is one probability per
// configuration). The checker's answer is "collision" iff its recorded
// probability > the threshold, the planner's rule; self-collision and joint
// limits are not labelled, so they are not part of the answer judged here.
//
// Threshold: the log does not record the per-check thresholds the planner
// judged with, only the scorer's (the info record's `threshold`). An
// explicit threshold replaces it; without either, 0.5. Each row says which.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/model/metrics.h"
#include "core/planning/query_log.h"

namespace scn::planning {
class ConfigurationScorer;
}  // namespace scn::planning

namespace scn::benchmarks {

struct QueryReportOptions {
  std::optional<double> threshold;  // none: each log's scorer threshold, else 0.5
  // ReportQueries: ask every recorded question again of the scorer this
  // makes for the recording's model frame (its X_BM: the checker's volume
  // where the recorded one had it; RescoreQuestions, query_rescore.h) and
  // judge its answers instead of the recorded ones; each method is then
  // named "<method> rescored by <name>".
  std::function<absl::StatusOr<std::unique_ptr<planning::ConfigurationScorer>>(const Pose& X_BM)>
      rescore;
  std::string rescore_name;
};

// One labelled recording: `method` is the folder under the report's root.
struct LabelledRecording {
  std::string method;
  std::string dir;
  planning::QueryLog questions;
  planning::QueryLog labels;
};

struct QueryReportRow {
  std::string method;
  planning::QuestionKind kind = planning::QuestionKind::kOther;
  // Empty: whole items. A link's name (RobotCollisionChecker::LinkColumnName,
  // "attached" for a held object):
  // that link's answers against its own labels, for configuration kinds
  // whose questions carry per-link answers (a rescored recording).
  std::string link;
  int64_t recordings = 0;     // recordings with a labelled item of this kind
  int64_t unlabelled = 0;     // recorded items without a label (late or skipped)
  int64_t out_of_volume = 0;  // labelled items the checker said were outside its volume
  // Over the labelled items: counts, accuracy, precision, recall at the
  // threshold; average_precision of the probabilities (NaN: no collision).
  BinaryMetrics metrics;
  double collision_rate = 0;      // positives / count
  double false_free_rate = 0;     // fn / (fn + tn): answered free, collides (0 when none free)
  double threshold = 0.5;         // the one used (the smallest when mixed_thresholds)
  bool mixed_thresholds = false;  // recordings judged with different thresholds
  std::string threshold_source;   // "flag", "log" or "default", joined by "+" when mixed
};

struct QueryReport {
  std::vector<std::string> recordings;  // dirs, in the order scored
  // By method, then kind (QuestionKind order), the whole items' row before
  // the kind's per-link rows (kLearnedLinks order); no empty rows.
  std::vector<QueryReportRow> rows;
};

// Scores `recordings`. DataLoss when a label record disagrees with its
// question's item count.
absl::StatusOr<QueryReport> ScoreRecordings(const std::vector<LabelledRecording>& recordings,
                                            const QueryReportOptions& options = {});

// Every labelled recording under `in_dir` (a directory holding
// questions.scnq and labels.scnq, at any depth, sorted), its method the
// first folder below `in_dir` (in_dir's own name for a recording at the
// root). The reader's errors; NotFound when there is none.
absl::StatusOr<QueryReport> ReportQueries(const std::string& in_dir,
                                          const QueryReportOptions& options = {});

// The report as a Markdown table (one row per method x kind) and as JSON
// ({"recordings": [...], "rows": [...]}, the same numbers; NaN AP is null).
std::string QueryReportMarkdown(const QueryReport& report);
std::string QueryReportJson(const QueryReport& report);

}  // namespace scn::benchmarks
