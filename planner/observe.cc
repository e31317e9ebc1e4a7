#include "planner/observe.h"

#include <utility>

#include "core/common/status.h"
#include "core/perception/normals.h"
#include "core/perception/shape_completion.h"

namespace scn::planner {
namespace {

std::vector<float> Flatten(const PointCloud& cloud) {
  return std::vector<float>(cloud.data(), cloud.data() + cloud.size());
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
  Observation obs;
  obs.frame = ToPerceptionFrame(frame, intrinsics);
  options.select_target = false;
  SCN_ASSIGN_OR_RETURN(obs.result, perception::Perceive(obs.frame, links, options));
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
  // The plane's height under the workspace (a table tilted by the fit's
  // tolerance differs by millimetres across it).
  const Vec3& n = r.table_B.normal_B;
  obs.perception.table_z = std::abs(n.z()) > 1e-6 ? -r.table_B.offset_m / n.z() : 0.0;

  const Vec3 viewpoint_B = obs.frame.X_BC.translation();
  for (const perception::Cluster& c : r.clusters) {
    const PointCloud points_B = perception::SelectRows(r.objects_B, c.index);
    SCN_ASSIGN_OR_RETURN(perception::NormalResult normals,
                         perception::EstimateNormals(points_B, viewpoint_B, options.target.normals));
    SCN_ASSIGN_OR_RETURN(perception::CompletedSurface hidden,
                         perception::CompleteOnTable(points_B, r.table_B, options.completion));
    planning::ObservedObject object;
    object.points_B = Flatten(points_B);
    object.normals_B = Flatten(normals.normals_B);
    object.inferred_points_B = Flatten(hidden.points_B);
    object.inferred_normals_B = Flatten(hidden.normals_B);
    obs.perception.objects.push_back(std::move(object));
  }
  return obs;
}

}  // namespace scn::planner
