#include "core/training/calibrate.h"

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/plot.h"
#include "core/common/status.h"

namespace scn {

std::vector<double> CalibrationGrid() {
  std::vector<double> grid;
  for (int i = 1; i <= 99; ++i) grid.push_back(i / 100.0);
  return grid;
}

absl::StatusOr<ThresholdCalibration> CalibrateThreshold(const EvalReport& report) {
  std::vector<float> scores;
  std::vector<uint8_t> labels;
  for (const QueryPrediction& p : report.predictions) {
    if (!p.in_volume) continue;
    scores.push_back(p.probability);
    labels.push_back(p.label);
  }
  if (scores.empty())
    return absl::InvalidArgumentError("threshold calibration: no in-volume query to calibrate on");
  const int64_t n = static_cast<int64_t>(scores.size());
  ThresholdCalibration c;
  c.curve = MetricsAtThresholds(scores.data(), labels.data(), n, CalibrationGrid());
  double best = -1;
  for (const BinaryMetrics& m : c.curve) best = std::max(best, m.accuracy);
  std::vector<size_t> tied;
  for (size_t i = 0; i < c.curve.size(); ++i) {
    if (c.curve[i].accuracy == best) tied.push_back(i);
  }
  const size_t pick = tied[tied.size() / 2];
  c.threshold = c.curve[pick].threshold;
  c.at_threshold = ComputeBinaryMetrics(scores.data(), labels.data(), n, c.threshold);
  c.at_previous = ComputeBinaryMetrics(scores.data(), labels.data(), n, report.threshold);
  return c;
}

namespace {

using Json = nlohmann::ordered_json;

// Parses a model file's metadata, lets `edit` change it (it holds an object
// "config"), and writes it back; the file is unchanged on any error.
absl::Status EditModelMetadata(ModelFile* file, const std::function<void(Json&)>& edit) {
  try {
    Json meta = Json::parse(file->metadata_json);
    if (!meta.is_object() || !meta.contains("config") || !meta["config"].is_object())
      return absl::InvalidArgumentError("model metadata has no config");
    edit(meta);
    file->metadata_json = meta.dump(2);
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("model metadata: ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status SetModelThreshold(ModelFile* file, double threshold,
                               const std::string& calibration_json) {
  if (!(threshold > 0.0 && threshold < 1.0))
    return absl::InvalidArgumentError(absl::StrCat("threshold ", threshold, " outside (0, 1)"));
  return EditModelMetadata(file, [&](Json& meta) {
    meta["config"]["default_threshold"] = threshold;
    meta["default_threshold"] = threshold;
    meta["calibration"] = Json::parse(calibration_json.empty() ? "{}" : calibration_json);
  });
}

absl::Status SetModelPlannerThreshold(ModelFile* file, double threshold,
                                      const std::string& note_json) {
  if (!(threshold >= 0.0 && threshold < 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("planner threshold ", threshold, " outside [0, 1) (0: none)"));
  return EditModelMetadata(file, [&](Json& meta) {
    if (threshold > 0) {
      meta["config"]["planner_threshold"] = threshold;
      meta["planner_operating_point"] = Json::parse(note_json.empty() ? "{}" : note_json);
    } else {
      meta["config"].erase("planner_threshold");
      meta.erase("planner_operating_point");
    }
  });
}

absl::Status SetModelPlannerQuestionThresholds(ModelFile* file,
                                               const std::map<std::string, double>& thresholds,
                                               const std::string& note_json) {
  for (const auto& [key, t] : thresholds) {
    if (key != "gripper_pose" && key != "configuration" && key != "mppi")
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown planner question '", key, "' (known: gripper_pose, configuration, mppi)"));
    if (!(t >= 0.0 && t < 1.0))
      return absl::InvalidArgumentError(
          absl::StrCat("planner threshold for ", key, " ", t, " outside [0, 1) (0: none)"));
  }
  return EditModelMetadata(file, [&](Json& meta) {
    Json& q = meta["config"]["planner_thresholds"];
    if (!q.is_object()) q = Json::object();
    for (const auto& [key, t] : thresholds) {
      if (t > 0)
        q[key] = t;
      else
        q.erase(key);
    }
    if (q.empty()) meta["config"].erase("planner_thresholds");
    meta["planner_question_thresholds"] = Json::parse(note_json.empty() ? "{}" : note_json);
  });
}

namespace {

// Strips `prefix` (ending in '/') from every string in `j` that starts with it.
void RelativizeStrings(Json& j, const std::string& prefix, int* count) {
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s.size() > prefix.size() && s.compare(0, prefix.size(), prefix) == 0) {
      j = s.substr(prefix.size());
      ++*count;
    }
  } else if (j.is_structured()) {
    for (auto& child : j) RelativizeStrings(child, prefix, count);
  }
}

}  // namespace

absl::Status RelativizeModelPaths(ModelFile* file, const std::string& base_dir, int* rewritten) {
  if (base_dir.empty() || base_dir.front() != '/')
    return absl::InvalidArgumentError(
        absl::StrCat("paths relative to '", base_dir, "': need an absolute folder"));
  std::string prefix = base_dir;
  while (prefix.size() > 1 && prefix.back() == '/') prefix.pop_back();
  prefix += '/';
  int count = 0;
  SCN_RETURN_IF_ERROR(
      EditModelMetadata(file, [&](Json& meta) { RelativizeStrings(meta, prefix, &count); }));
  if (rewritten != nullptr) *rewritten = count;
  return absl::OkStatus();
}

absl::Status WriteThresholdCurvePng(const std::string& path, const ThresholdCalibration& c,
                                    const std::string& title) {
  PlotSeries accuracy, precision, recall, chosen;
  accuracy.name = "accuracy";
  precision.name = "precision";
  recall.name = "recall";
  for (const BinaryMetrics& m : c.curve) {
    accuracy.x.push_back(m.threshold);
    accuracy.y.push_back(m.accuracy);
    precision.x.push_back(m.threshold);
    precision.y.push_back(m.precision);
    recall.x.push_back(m.threshold);
    recall.y.push_back(m.recall);
  }
  chosen.name = absl::StrFormat("chosen %.2f: accuracy %.4f", c.threshold, c.at_threshold.accuracy);
  chosen.x = {c.threshold};
  chosen.y = {c.at_threshold.accuracy};
  chosen.markers = true;
  PlotOptions o;
  o.width = 640;
  o.height = 480;
  o.title = title;
  o.x_label = "threshold";
  o.y_label = "validation accuracy / precision / recall";
  o.x_min = 0;
  o.x_max = 1;
  o.legend_position = LegendPosition::kBottomLeft;
  return WriteLinePlot(path, {accuracy, precision, recall, chosen}, o);
}

}  // namespace scn
