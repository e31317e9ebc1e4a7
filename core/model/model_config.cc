#include "core/model/model_config.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/status.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

using Json = nlohmann::json;

absl::Status CheckWidths(const std::vector<int>& widths, const std::string& what) {
  if (widths.empty()) return absl::InvalidArgumentError(what + ": no layers");
  for (int w : widths) {
    if (w <= 0 || w > (1 << 16)) {
      return absl::InvalidArgumentError(absl::StrCat(what, ": bad width ", w));
    }
  }
  return absl::OkStatus();
}

void AddLinear(std::vector<TensorSpec>* out, const std::string& prefix, int in, int out_w) {
  out->push_back({prefix + ".weight", {out_w, in}});
  out->push_back({prefix + ".bias", {out_w}});
}

Json SaToJson(const SetAbstractionConfig& sa) {
  return Json{{"centroids", sa.centroids},
              {"radius", sa.radius},
              {"neighbours", sa.neighbours},
              {"mlp", sa.mlp}};
}

SetAbstractionConfig SaFromJson(const Json& j) {
  SetAbstractionConfig sa;
  sa.centroids = j.at("centroids").get<int>();
  sa.radius = j.at("radius").get<double>();
  sa.neighbours = j.at("neighbours").get<int>();
  sa.mlp = j.at("mlp").get<std::vector<int>>();
  return sa;
}

Json VecToJson(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Vec3 VecFromJson(const Json& j) {
  if (!j.is_array() || j.size() != 3) throw std::invalid_argument("expected 3 numbers");
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

}  // namespace

std::array<int, 3> ModelConfig::GridDims() const {
  std::array<int, 3> dims{};
  for (int k = 0; k < 3; ++k) {
    dims[k] = static_cast<int>(std::lround((volume_upper[k] - volume_lower[k]) / voxel_size[k]));
  }
  return dims;
}

std::array<int, 3> ModelConfig::CoarseGridDims() const {
  const auto d = GridDims();
  return {d[0] / 2, d[1] / 2, d[2] / 2};
}

int ModelConfig::NumFineVoxels() const {
  const auto d = GridDims();
  return d[0] * d[1] * d[2];
}

int ModelConfig::NumCoarseVoxels() const {
  const auto d = CoarseGridDims();
  return d[0] * d[1] * d[2];
}

std::vector<std::string> ModelConfigPresetNames() { return {"paper", "compact"}; }

absl::StatusOr<ModelConfig> ModelConfigPreset(const std::string& name) {
  ModelConfig c;  // defaults are the paper's sizes
  if (name == "paper") return c;
  if (name == "compact") {
    c.name = "compact";
    c.scene_point_mlp = {64, 128};
    c.scene_conv1 = 256;
    c.scene_conv2 = 512;
    c.sa1.mlp = {32, 64};
    c.sa2.mlp = {64, 128};
    c.sa3_mlp = {128, 256};
    c.object_fc = {512, 512};
    c.classifier = {512, 128};
    return c;
  }
  return absl::NotFoundError(absl::StrCat("unknown model config '", name, "' (known: ",
                                          absl::StrJoin(ModelConfigPresetNames(), ", "), ")"));
}

absl::Status ValidateModelConfig(const ModelConfig& c) {
  for (int k = 0; k < 3; ++k) {
    const double extent = c.volume_upper[k] - c.volume_lower[k];
    if (!(extent > 0) || !(c.voxel_size[k] > 0)) {
      return absl::InvalidArgumentError("scene volume and voxel size must be positive");
    }
    const double cells = extent / c.voxel_size[k];
    if (std::abs(cells - std::round(cells)) > 1e-6 * std::max(1.0, cells)) {
      return absl::InvalidArgumentError(absl::StrCat("volume extent ", extent,
                                                     " is not a whole number of voxels of ",
                                                     c.voxel_size[k], " on axis ", k));
    }
  }
  for (int d : c.GridDims()) {
    if (d < 4 || d % 4 != 0 || d > 1024) {
      return absl::InvalidArgumentError(
          absl::StrCat("fine grid dimension ", d, " must be a positive multiple of 4"));
    }
  }
  SCN_RETURN_IF_ERROR(CheckWidths(c.scene_point_mlp, "scene point MLP"));
  SCN_RETURN_IF_ERROR(CheckWidths({c.scene_conv1, c.scene_conv2}, "scene convolutions"));
  SCN_RETURN_IF_ERROR(CheckWidths(c.sa1.mlp, "SA1 MLP"));
  SCN_RETURN_IF_ERROR(CheckWidths(c.sa2.mlp, "SA2 MLP"));
  SCN_RETURN_IF_ERROR(CheckWidths(c.sa3_mlp, "SA3 MLP"));
  SCN_RETURN_IF_ERROR(CheckWidths(c.object_fc, "object FC"));
  SCN_RETURN_IF_ERROR(CheckWidths(c.classifier, "classifier"));
  if (c.object_points <= 0 || c.scene_points <= 0) {
    return absl::InvalidArgumentError("point counts must be positive");
  }
  if (c.sa1.centroids <= 0 || c.sa1.centroids > c.object_points || c.sa2.centroids <= 0 ||
      c.sa2.centroids > c.sa1.centroids) {
    return absl::InvalidArgumentError(
        "set abstraction centroids must satisfy 0 < sa2 <= sa1 <= object points");
  }
  if (c.sa1.neighbours <= 0 || c.sa2.neighbours <= 0 || !(c.sa1.radius > 0) ||
      !(c.sa2.radius > 0)) {
    return absl::InvalidArgumentError("set abstraction radius and neighbours must be positive");
  }
  if (!(c.default_threshold >= 0 && c.default_threshold <= 1)) {
    return absl::InvalidArgumentError("default threshold must lie in [0, 1]");
  }
  for (double t : {c.planner_threshold, c.planner_gripper_threshold,
                   c.planner_configuration_threshold, c.planner_mppi_threshold}) {
    if (!(t >= 0 && t < 1))
      return absl::InvalidArgumentError("planner thresholds must lie in [0, 1) (0: none)");
  }
  const Mat3 R = c.X_MW.linear();
  if (!ValidateRotation(R).ok() || !c.X_MW.translation().allFinite()) {
    return absl::InvalidArgumentError("X_MW is not a rigid transform");
  }
  return absl::OkStatus();
}

std::string ModelConfigToJson(const ModelConfig& c, int indent) {
  double x[16];
  PoseToRowMajor(c.X_MW, x);
  Json j;
  j["name"] = c.name;
  j["volume_lower"] = VecToJson(c.volume_lower);
  j["volume_upper"] = VecToJson(c.volume_upper);
  j["voxel_size"] = VecToJson(c.voxel_size);
  j["X_MW"] = std::vector<double>(x, x + 16);
  j["scene_point_mlp"] = c.scene_point_mlp;
  j["scene_conv1"] = c.scene_conv1;
  j["scene_conv2"] = c.scene_conv2;
  j["sa1"] = SaToJson(c.sa1);
  j["sa2"] = SaToJson(c.sa2);
  j["sa3_mlp"] = c.sa3_mlp;
  j["object_fc"] = c.object_fc;
  j["classifier"] = c.classifier;
  j["object_points"] = c.object_points;
  j["scene_points"] = c.scene_points;
  j["default_threshold"] = c.default_threshold;
  // Written only when set, so that configs without one keep their bytes.
  if (c.planner_threshold > 0) j["planner_threshold"] = c.planner_threshold;
  Json per_question = Json::object();
  if (c.planner_gripper_threshold > 0) per_question["gripper_pose"] = c.planner_gripper_threshold;
  if (c.planner_configuration_threshold > 0)
    per_question["configuration"] = c.planner_configuration_threshold;
  if (c.planner_mppi_threshold > 0) per_question["mppi"] = c.planner_mppi_threshold;
  if (!per_question.empty()) j["planner_thresholds"] = per_question;
  return j.dump(indent);
}

absl::StatusOr<ModelConfig> ModelConfigFromJson(const std::string& json_text) {
  ModelConfig c;
  try {
    const Json j = Json::parse(json_text);
    c.name = j.value("name", std::string("custom"));
    c.volume_lower = VecFromJson(j.at("volume_lower"));
    c.volume_upper = VecFromJson(j.at("volume_upper"));
    c.voxel_size = VecFromJson(j.at("voxel_size"));
    if (j.contains("X_MW")) {
      const auto x = j.at("X_MW").get<std::vector<double>>();
      if (x.size() != 16) throw std::invalid_argument("X_MW needs 16 numbers");
      c.X_MW = PoseFromRowMajor(x.data());
    }
    c.scene_point_mlp = j.at("scene_point_mlp").get<std::vector<int>>();
    c.scene_conv1 = j.at("scene_conv1").get<int>();
    c.scene_conv2 = j.at("scene_conv2").get<int>();
    c.sa1 = SaFromJson(j.at("sa1"));
    c.sa2 = SaFromJson(j.at("sa2"));
    c.sa3_mlp = j.at("sa3_mlp").get<std::vector<int>>();
    c.object_fc = j.at("object_fc").get<std::vector<int>>();
    c.classifier = j.at("classifier").get<std::vector<int>>();
    c.object_points = j.at("object_points").get<int>();
    c.scene_points = j.at("scene_points").get<int>();
    c.default_threshold = j.at("default_threshold").get<double>();
    c.planner_threshold = j.value("planner_threshold", 0.0);
    if (j.contains("planner_thresholds")) {
      const Json& q = j.at("planner_thresholds");
      for (const auto& [key, value] : q.items())
        if (key != "gripper_pose" && key != "configuration" && key != "mppi")
          throw std::invalid_argument("planner_thresholds: unknown question '" + key +
                                      "' (known: gripper_pose, configuration, mppi)");
      c.planner_gripper_threshold = q.value("gripper_pose", 0.0);
      c.planner_configuration_threshold = q.value("configuration", 0.0);
      c.planner_mppi_threshold = q.value("mppi", 0.0);
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("bad model config JSON: ", e.what()));
  }
  SCN_RETURN_IF_ERROR(ValidateModelConfig(c));
  return c;
}

std::vector<TensorSpec> ExpectedTensors(const ModelConfig& c) {
  std::vector<TensorSpec> t;
  int in = 3;
  for (size_t i = 0; i < c.scene_point_mlp.size(); ++i) {
    AddLinear(&t, absl::StrCat("scene.mlp.", i), in, c.scene_point_mlp[i]);
    in = c.scene_point_mlp[i];
  }
  t.push_back({"scene.conv1.weight", {c.scene_conv1, in, 3, 3, 3}});
  t.push_back({"scene.conv1.bias", {c.scene_conv1}});
  t.push_back({"scene.conv2.weight", {c.scene_conv2, c.scene_conv1, 3, 3, 3}});
  t.push_back({"scene.conv2.bias", {c.scene_conv2}});
  t.push_back({"scene.deconv.weight", {c.scene_conv2, c.scene_conv1, 2, 2, 2}});
  t.push_back({"scene.deconv.bias", {c.scene_conv1}});

  in = 3;
  for (size_t i = 0; i < c.sa1.mlp.size(); ++i) {
    AddLinear(&t, absl::StrCat("object.sa1.mlp.", i), in, c.sa1.mlp[i]);
    in = c.sa1.mlp[i];
  }
  in += 3;
  for (size_t i = 0; i < c.sa2.mlp.size(); ++i) {
    AddLinear(&t, absl::StrCat("object.sa2.mlp.", i), in, c.sa2.mlp[i]);
    in = c.sa2.mlp[i];
  }
  in += 3;
  for (size_t i = 0; i < c.sa3_mlp.size(); ++i) {
    AddLinear(&t, absl::StrCat("object.sa3.mlp.", i), in, c.sa3_mlp[i]);
    in = c.sa3_mlp[i];
  }
  for (size_t i = 0; i < c.object_fc.size(); ++i) {
    AddLinear(&t, absl::StrCat("object.fc.", i), in, c.object_fc[i]);
    in = c.object_fc[i];
  }
  in = c.ClassifierInputWidth();
  for (size_t i = 0; i < c.classifier.size(); ++i) {
    AddLinear(&t, absl::StrCat("classifier.fc.", i), in, c.classifier[i]);
    in = c.classifier[i];
  }
  AddLinear(&t, absl::StrCat("classifier.fc.", c.classifier.size()), in, 1);
  return t;
}

int64_t NumParameters(const ModelConfig& config) {
  int64_t n = 0;
  for (const auto& spec : ExpectedTensors(config)) {
    int64_t k = 1;
    for (int64_t d : spec.shape) k *= d;
    n += k;
  }
  return n;
}

}  // namespace scn
