// Decision-threshold calibration on a validation set (never the test set):
// the threshold that maximises accuracy over a fine grid, written into a
// model file's config and metadata. Torch-free (works on an EvalReport).
#pragma once

#include <map>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/model/model_file.h"
#include "core/training/evaluate.h"

namespace scn {

struct ThresholdCalibration {
  double threshold = 0.5;         // the accuracy-maximising threshold
  BinaryMetrics at_threshold;     // metrics there
  BinaryMetrics at_previous;      // metrics at the report's threshold
  std::vector<BinaryMetrics> curve;  // one per grid threshold
};

// 0.01, 0.02, ..., 0.99.
std::vector<double> CalibrationGrid();

// Accuracy at every grid threshold over the report's in-volume queries; the
// best accuracy wins, and among equal accuracies the middle threshold of the
// tied ones. InvalidArgument when the report has no in-volume query.
absl::StatusOr<ThresholdCalibration> CalibrateThreshold(const EvalReport& report);

// Sets config.default_threshold and the metadata's "default_threshold" of a
// model file to `threshold` and records `calibration_json` (a JSON object)
// under metadata["calibration"]. InvalidArgument for a threshold outside
// (0, 1) or metadata without a config.
absl::Status SetModelThreshold(ModelFile* file, double threshold,
                               const std::string& calibration_json);

// Sets config.planner_threshold of a model file to `threshold` (in (0, 1);
// 0 removes it) and records `note_json` (a JSON object: where the point was
// read) under metadata["planner_operating_point"]. The default threshold and
// its calibration stay as they are.
absl::Status SetModelPlannerThreshold(ModelFile* file, double threshold,
                                      const std::string& note_json);

// Sets the planner's per-question operating points (config
// "planner_thresholds": keys gripper_pose, configuration, mppi, each in
// (0, 1); 0 removes that key) and records `note_json` under
// metadata["planner_question_thresholds"]. InvalidArgument for an unknown
// key or a value outside [0, 1).
absl::Status SetModelPlannerQuestionThresholds(ModelFile* file,
                                               const std::map<std::string, double>& thresholds,
                                               const std::string& note_json);

// Rewrites every metadata string that names a path under `base_dir` (an
// absolute folder) relative to it, so that a published model file records
// where its data came from without naming the machine it was trained on.
// Other strings, and the weights, stay as they are. Sets `*rewritten` (when
// given) to the number of strings changed. InvalidArgument for a relative or
// empty `base_dir`, or metadata without a config.
absl::Status RelativizeModelPaths(ModelFile* file, const std::string& base_dir,
                                  int* rewritten = nullptr);

// Accuracy (and precision, recall) against threshold, the chosen threshold
// marked.
absl::Status WriteThresholdCurvePng(const std::string& path, const ThresholdCalibration& c,
                                    const std::string& title);

}  // namespace scn
