#include "planner/observe.h"

#include <map>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/perception/mirror_completion.h"
#include "core/perception/normals.h"
#include "core/perception/shape_completion.h"

namespace scn::planner {
namespace {

std::vector<float> Flatten(const PointCloud& cloud) {
  return std::vector<float>(cloud.data(), cloud.data() + cloud.size());
}

// One object from its points in B: normals toward the camera and the
// hidden surface completed on the table.
absl::StatusOr<planning::ObservedObject> ObjectFrom(const PointCloud& points_B,
                                                    const Observation& obs,
                                                    const perception::PerceptionOptions& options) {
  const Vec3 viewpoint_B = obs.frame.X_BC.translation();
  SCN_ASSIGN_OR_RETURN(perception::NormalResult normals,
                       perception::EstimateNormals(points_B, viewpoint_B, options.target.normals));
  planning::ObservedObject object;
  object.points_B = Flatten(points_B);
  object.normals_B = Flatten(normals.normals_B);
  if (options.mirror_completion) {
    SCN_ASSIGN_OR_RETURN(
        perception::HalfTurnSurface turned,
        perception::CompleteByHalfTurn(points_B, normals.normals_B, obs.result.table_B, obs.frame,
                                       options.mirror, options.completion));
    if (turned.found) {
      object.inferred_points_B = Flatten(turned.points_B);
      object.inferred_normals_B = Flatten(turned.normals_B);
      return object;
    }
  }
  SCN_ASSIGN_OR_RETURN(
      perception::CompletedSurface hidden,
      perception::CompleteOnTable(points_B, obs.result.table_B, options.completion));
  object.inferred_points_B = Flatten(hidden.points_B);
  object.inferred_normals_B = Flatten(hidden.normals_B);
  return object;
}

// Perception up to the clusters, and the table plane's height.
absl::StatusOr<Observation> PerceiveFrame(const client::DepthFrame& frame,
                                          const CameraIntrinsics& intrinsics,
                                          const panda::LinkCollisionModel& links,
                                          perception::PerceptionOptions* options) {
  Observation obs;
  obs.frame = ToPerceptionFrame(frame, intrinsics);
  options->select_target = false;
  SCN_ASSIGN_OR_RETURN(obs.result, perception::Perceive(obs.frame, links, *options));
  // The plane's height under the workspace (a table tilted by the fit's
  // tolerance differs by millimetres across it).
  const Vec3& n = obs.result.table_B.normal_B;
  obs.perception.table_z = std::abs(n.z()) > 1e-6 ? -obs.result.table_B.offset_m / n.z() : 0.0;
  return obs;
}

}  // namespace

perception::DepthFrame ToPerceptionFrame(const client::DepthFrame& frame,
                                         const CameraIntrinsics& intrinsics) {
  perception::DepthFrame out;
  out.intrinsics = intrinsics;
  out.intrinsics.width = frame.image.width;
  out.intrinsics.height = frame.image.height;
  out.depth_m = frame.image.depth;
  out.X_BC = frame.X_BC;
  out.q = frame.state.q;
  out.finger_opening_m = frame.state.finger_width;
  return out;
}

absl::StatusOr<Observation> Observe(const client::DepthFrame& frame,
                                    const CameraIntrinsics& intrinsics,
                                    const panda::LinkCollisionModel& links,
                                    perception::PerceptionOptions options) {
  SCN_ASSIGN_OR_RETURN(Observation obs, PerceiveFrame(frame, intrinsics, links, &options));
  const perception::PerceptionResult& r = obs.result;

  // The background: the table and unclustered points above it, from the
  // pixel labels (the cloud is deprojected again: cheap, and Perceive does
  // not keep its per-stage clouds).
  SCN_ASSIGN_OR_RETURN(perception::DepthToCloudResult cloud,
                       perception::DepthToCloud(obs.frame, options.cloud));
  for (int64_t i = 0; i < cloud.num_points(); ++i) {
    const int32_t label = r.pixel_label[cloud.pixel_index[i]];
    std::vector<float>* to = label == perception::kLabelTable         ? &obs.perception.table_B
                             : label == perception::kLabelUnclustered ? &obs.perception.background_B
                                                                      : nullptr;
    if (to == nullptr) continue;
    for (int k = 0; k < 3; ++k) to->push_back(cloud.cloud_B(i, k));
  }
  for (const perception::Cluster& c : r.clusters) {
    SCN_ASSIGN_OR_RETURN(planning::ObservedObject object,
                         ObjectFrom(perception::SelectRows(r.objects_B, c.index), obs, options));
    obs.perception.objects.push_back(std::move(object));
  }
  return obs;
}

absl::StatusOr<Observation> ObserveWithMasks(const client::DepthFrame& frame,
                                             const CameraIntrinsics& intrinsics,
                                             const panda::LinkCollisionModel& links,
                                             perception::PerceptionOptions options) {
  const size_t pixels = static_cast<size_t>(frame.image.width) * frame.image.height;
  if (frame.image.segment.size() != pixels ||
      frame.sim_label_object_ids.size() != frame.sim_label_kinds.size()) {
    return absl::InvalidArgumentError(
        "ObserveWithMasks: the frame carries no simulator segments (ask for sim_segments)");
  }
  SCN_ASSIGN_OR_RETURN(Observation obs, PerceiveFrame(frame, intrinsics, links, &options));
  const perception::PerceptionResult& r = obs.result;
  SCN_ASSIGN_OR_RETURN(perception::DepthToCloudResult cloud,
                       perception::DepthToCloud(obs.frame, options.cloud));
  // Every point perception kept (the table, clusters, unclustered points
  // above the table) goes to the object its mask names, to the table where
  // the table's mask covers it (perception may leave a rim of table points
  // at an object's foot, which would read as an obstacle beside the
  // fingers), else to the table or the background as perception labelled
  // it.
  static const std::string kNoKind;
  std::map<int, std::vector<int32_t>> rows_of_object;
  std::vector<int64_t> unmasked, table_rows;
  for (int64_t i = 0; i < cloud.num_points(); ++i) {
    const int64_t pixel = cloud.pixel_index[i];
    const int32_t label = r.pixel_label[pixel];
    if (label != perception::kLabelTable && label != perception::kLabelUnclustered && label < 0)
      continue;  // the robot, outside the workspace, below the table, no return
    const int32_t segment = frame.image.segment[pixel];
    const bool labelled =
        segment >= 0 && segment < static_cast<int32_t>(frame.sim_label_kinds.size());
    const std::string& kind = labelled ? frame.sim_label_kinds[segment] : kNoKind;
    if (kind == "object") {
      rows_of_object[frame.sim_label_object_ids[segment]].push_back(static_cast<int32_t>(i));
    } else if (kind == "table") {
      table_rows.push_back(i);
    } else {
      unmasked.push_back(i);
    }
  }
  auto add = [&](int64_t i, std::vector<float>* to) {
    for (int k = 0; k < 3; ++k) to->push_back(cloud.cloud_B(i, k));
  };
  for (int64_t i : table_rows) add(i, &obs.perception.table_B);
  for (int64_t i : unmasked) {
    add(i, r.pixel_label[cloud.pixel_index[i]] == perception::kLabelTable
               ? &obs.perception.table_B
               : &obs.perception.background_B);
  }
  for (const auto& [id, rows] : rows_of_object) {
    if (static_cast<int>(rows.size()) < options.clusters.min_points) {
      for (int32_t i : rows) add(i, &obs.perception.background_B);  // a sliver: still an obstacle
      continue;
    }
    SCN_ASSIGN_OR_RETURN(planning::ObservedObject object,
                         ObjectFrom(perception::SelectRows(cloud.cloud_B, rows), obs, options));
    object.sim_object_id = id;
    obs.perception.objects.push_back(std::move(object));
    obs.sim_object_ids.push_back(id);
  }
  return obs;
}

}  // namespace scn::planner
