#include "core/benchmarks/query_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/benchmarks/query_pairs.h"
#include "core/benchmarks/query_rescore.h"
#include "core/common/status.h"
#include "core/engine/robot_checker.h"

namespace scn::benchmarks {
namespace fs = std::filesystem;
using planning::QuestionKind;

namespace {

struct Judged {
  std::vector<float> scores;
  std::vector<uint8_t> labels;
};

struct Accumulator {
  std::map<double, Judged> by_threshold;  // items judged at each threshold
  Judged all;                             // pooled, for AP
  std::set<std::string> sources;
  std::set<std::string> dirs;
  int64_t unlabelled = 0, out_of_volume = 0;
};

QuestionKind KindOf(uint8_t k) {
  return k < planning::kNumQuestionKinds ? static_cast<QuestionKind>(k) : QuestionKind::kOther;
}

// The threshold a recording's answers are judged at, and where it came from.
std::pair<double, std::string> ThresholdOf(const planning::QueryLog& questions,
                                           const QueryReportOptions& options) {
  if (options.threshold.has_value()) return {*options.threshold, "flag"};
  if (!questions.info_json.empty()) {
    const nlohmann::json info = nlohmann::json::parse(questions.info_json, nullptr, false);
    if (info.is_object() && info.contains("threshold") && info["threshold"].is_number())
      return {info["threshold"].get<double>(), "log"};
  }
  return {0.5, "default"};
}

double Ratio(int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / b : 0.0; }

// A per-link row's name (-1: whole items, no name).
std::string LinkLabel(int link) {
  return link < 0 ? "" : RobotCollisionChecker::LinkColumnName(link);
}

}  // namespace

absl::StatusOr<QueryReport> ScoreRecordings(const std::vector<LabelledRecording>& recordings,
                                            const QueryReportOptions& options) {
  // (method, kind, link): link -1 for whole items.
  std::map<std::tuple<std::string, int, int>, Accumulator> acc;
  QueryReport report;
  for (const LabelledRecording& rec : recordings) {
    report.recordings.push_back(rec.dir);
    const auto [threshold, source] = ThresholdOf(rec.questions, options);
    std::map<uint64_t, const planning::QuestionLabels*> label_of;
    for (const planning::QuestionLabels& l : rec.labels.labels) label_of[l.question_id] = &l;

    // Adds a question's m items: kinds, probabilities, out-of-volume flags;
    // `collides(k)` the label of item k.
    // Adds one judged answer of item k (of kind `kind`) to its accumulator.
    auto judge = [&](const std::string& method, int kind, int link, float p, uint8_t y,
                     bool oov) {
      Accumulator& a = acc[{method, kind, link}];
      a.by_threshold[threshold].scores.push_back(p);
      a.by_threshold[threshold].labels.push_back(y);
      a.all.scores.push_back(p);
      a.all.labels.push_back(y);
      a.sources.insert(source);
      a.dirs.insert(rec.dir);
      if (oov) ++a.out_of_volume;
    };
    auto add = [&](uint64_t id, const std::vector<uint8_t>& kinds, const std::vector<float>& p,
                   const std::vector<uint8_t>& oov, bool configuration,
                   const planning::ConfigQuestion* links) -> absl::Status {
      const size_t m = p.size();
      const auto it = label_of.find(id);
      if (it == label_of.end()) {
        for (size_t k = 0; k < m; ++k)
          ++acc[{rec.method, static_cast<int>(KindOf(k < kinds.size() ? kinds[k] : 0)), -1}]
                .unlabelled;
        return absl::OkStatus();
      }
      const planning::QuestionLabels& l = *it->second;
      const bool per_link = configuration && l.num_links > 0;
      if (l.labels.size() != m ||
          (per_link && l.link_labels.size() != m * static_cast<size_t>(l.num_links))) {
        return absl::DataLossError(absl::StrFormat(
            "ScoreRecordings: %s: question %d has %d items, its labels %d (%d per-link)", rec.dir,
            id, m, l.labels.size(), l.link_labels.size()));
      }
      for (size_t k = 0; k < m; ++k) {
        uint8_t y = l.labels[k] != 0;
        if (per_link) {  // the configuration collides when any link does
          y = 0;
          for (int j = 0; j < l.num_links; ++j) y |= l.link_labels[k * l.num_links + j] != 0;
        }
        const int kind = static_cast<int>(KindOf(k < kinds.size() ? kinds[k] : 0));
        judge(rec.method, kind, -1, p[k], y, k < oov.size() && oov[k] != 0);
        // Each link's answer against its own label, when both are there.
        const int L = links != nullptr ? links->num_links : 0;
        if (!per_link || L != l.num_links ||
            links->link_probabilities.size() != m * static_cast<size_t>(L)) {
          continue;
        }
        for (int j = 0; j < L; ++j)
          judge(rec.method, kind, j, links->link_probabilities[k * L + j],
                l.link_labels[k * L + j] != 0, false);
      }
      return absl::OkStatus();
    };
    for (const planning::PoseQuestion& q : rec.questions.pose_questions)
      SCN_RETURN_IF_ERROR(
          add(q.question_id, q.kinds, q.probabilities, q.out_of_volume, false, nullptr));
    for (const planning::ConfigQuestion& q : rec.questions.config_questions)
      SCN_RETURN_IF_ERROR(
          add(q.question_id, q.kinds, q.probabilities, q.out_of_volume, true, &q));
  }

  for (const auto& [key, a] : acc) {
    QueryReportRow row;
    row.method = std::get<0>(key);
    row.kind = static_cast<QuestionKind>(std::get<1>(key));
    row.link = LinkLabel(std::get<2>(key));
    row.recordings = static_cast<int64_t>(a.dirs.size());
    row.unlabelled = a.unlabelled;
    row.out_of_volume = a.out_of_volume;
    BinaryMetrics& m = row.metrics;
    // Confusion counts at each recording's threshold, summed; AP pooled.
    for (const auto& [thr, j] : a.by_threshold) {
      const BinaryMetrics part = ComputeBinaryMetrics(j.scores.data(), j.labels.data(),
                                                      static_cast<int64_t>(j.scores.size()), thr);
      m.count += part.count;
      m.positives += part.positives;
      m.tp += part.tp;
      m.fp += part.fp;
      m.tn += part.tn;
      m.fn += part.fn;
    }
    row.threshold =
        a.by_threshold.empty() ? ThresholdOf({}, options).first : a.by_threshold.begin()->first;
    row.mixed_thresholds = a.by_threshold.size() > 1;
    m.threshold = row.threshold;
    row.threshold_source =
        a.sources.empty() ? ThresholdOf({}, options).second : absl::StrJoin(a.sources, "+");
    m.accuracy = Ratio(m.tp + m.tn, m.count);
    m.precision = Ratio(m.tp, m.tp + m.fp);
    m.recall = Ratio(m.tp, m.tp + m.fn);
    m.f1 = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0;
    m.average_precision = AveragePrecision(a.all.scores.data(), a.all.labels.data(),
                                           static_cast<int64_t>(a.all.scores.size()));
    row.collision_rate = Ratio(m.positives, m.count);
    row.false_free_rate = Ratio(m.fn, m.fn + m.tn);
    report.rows.push_back(std::move(row));
  }
  return report;
}

absl::StatusOr<QueryReport> ReportQueries(const std::string& in_dir,
                                          const QueryReportOptions& options) {
  SCN_ASSIGN_OR_RETURN(const std::vector<std::string> dirs, LabelledRecordingDirs(in_dir));
  std::vector<LabelledRecording> recordings;
  // Canonical, so "DIR/" and "." name their method folders alike.
  auto canonical = [](const std::string& p) {
    std::error_code ec;
    fs::path c = fs::weakly_canonical(p, ec);
    return ec ? fs::path(p).lexically_normal() : c;
  };
  const fs::path root = canonical(in_dir);
  for (const std::string& dir : dirs) {
    LabelledRecording rec;
    rec.dir = dir;
    const fs::path rel = canonical(dir).lexically_relative(root);
    rec.method = (rel.empty() || rel == ".") ? root.filename().string() : rel.begin()->string();
    SCN_ASSIGN_OR_RETURN(rec.questions,
                         planning::ReadQueryLog(dir + "/" + planning::kQuestionsFile));
    SCN_ASSIGN_OR_RETURN(rec.labels, planning::ReadQueryLog(dir + "/" + planning::kLabelsFile));
    if (options.rescore) {
      if (!rec.questions.has_X_BM) {
        return absl::FailedPreconditionError(
            absl::StrCat(dir, ": the log records no model frame X_BM to rescore in"));
      }
      SCN_ASSIGN_OR_RETURN(std::unique_ptr<planning::ConfigurationScorer> scorer,
                           options.rescore(rec.questions.X_BM));
      SCN_ASSIGN_OR_RETURN(rec.questions, RescoreQuestions(rec.questions, *scorer));
      rec.method = absl::StrCat(rec.method, " rescored by ", options.rescore_name);
    }
    recordings.push_back(std::move(rec));
  }
  return ScoreRecordings(recordings, options);
}

std::string QueryReportMarkdown(const QueryReport& report) {
  std::string out =
      "| method | kind | items | collision rate | accuracy | false-free rate | precision | "
      "recall | AP | threshold | unlabelled | out of volume |\n"
      "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |\n";
  for (const QueryReportRow& r : report.rows) {
    const BinaryMetrics& m = r.metrics;
    const std::string ap =
        std::isnan(m.average_precision) ? "n/a" : absl::StrFormat("%.3f", m.average_precision);
    const std::string thr = absl::StrFormat("%.3g%s (%s)", r.threshold,
                                            r.mixed_thresholds ? " mixed" : "", r.threshold_source);
    absl::StrAppendFormat(
        &out, "| %s | %s | %d | %.3f | %.3f | %.3f | %.3f | %.3f | %s | %s | %d | %d |\n", r.method,
        r.link.empty() ? std::string(planning::QuestionKindName(r.kind))
                       : absl::StrCat(planning::QuestionKindName(r.kind), ": ", r.link),
        m.count, r.collision_rate, m.accuracy,
        r.false_free_rate, m.precision, m.recall, ap, thr, r.unlabelled, r.out_of_volume);
  }
  return out;
}

std::string QueryReportJson(const QueryReport& report) {
  nlohmann::json rows = nlohmann::json::array();
  for (const QueryReportRow& r : report.rows) {
    const BinaryMetrics& m = r.metrics;
    nlohmann::json ap = nullptr;
    if (!std::isnan(m.average_precision)) ap = m.average_precision;
    rows.push_back({{"method", r.method},
                    {"kind", planning::QuestionKindName(r.kind)},
                    {"link", r.link},
                    {"recordings", r.recordings},
                    {"items", m.count},
                    {"collisions", m.positives},
                    {"tp", m.tp},
                    {"fp", m.fp},
                    {"tn", m.tn},
                    {"fn", m.fn},
                    {"collision_rate", r.collision_rate},
                    {"accuracy", m.accuracy},
                    {"false_free_rate", r.false_free_rate},
                    {"precision", m.precision},
                    {"recall", m.recall},
                    {"average_precision", ap},
                    {"threshold", r.threshold},
                    {"mixed_thresholds", r.mixed_thresholds},
                    {"threshold_source", r.threshold_source},
                    {"unlabelled", r.unlabelled},
                    {"out_of_volume", r.out_of_volume}});
  }
  nlohmann::json out = {{"recordings", report.recordings}, {"rows", rows}};
  return out.dump(2) + "\n";
}

}  // namespace scn::benchmarks
