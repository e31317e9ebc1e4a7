#include "core/perception/perceive.h"

#include <chrono>

namespace scn::perception {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

absl::StatusOr<PerceptionResult> Perceive(const DepthFrame& frame,
                                          const panda::LinkCollisionModel& model,
                                          const PerceptionOptions& options) {
  const Clock::time_point start = Clock::now();
  PerceptionResult out;
  const Vec3 viewpoint_B = frame.X_BC.translation();

  Clock::time_point t = Clock::now();
  absl::StatusOr<DepthToCloudResult> cloud = DepthToCloud(frame, options.cloud);
  if (!cloud.ok()) return cloud.status();
  out.times.cloud_ms = MsSince(t);
  out.num_pixels = cloud->num_pixels;
  out.num_points = cloud->num_points();
  out.pixel_label.assign(size_t(out.num_pixels), kLabelNoReturn);

  t = Clock::now();
  absl::StatusOr<RobotFilterResult> robot = RemoveRobot(
      cloud->cloud_B, frame.q, frame.finger_opening_m, model, options.robot);
  if (!robot.ok()) return robot.status();
  out.times.robot_ms = MsSince(t);
  out.num_robot_points = robot->num_removed();
  out.robot_points_per_link = robot->removed_per_link;

  t = Clock::now();
  absl::StatusOr<WorkspaceCropResult> crop = CropToWorkspace(robot->kept_B, options.workspace);
  if (!crop.ok()) return crop.status();
  out.times.crop_ms = MsSince(t);
  out.num_outside_workspace = crop->num_removed();

  // Pixels of each stage's rows: stage k's row i came from pixel
  // pixel_of_k[i]; labels are written as the stages decide.
  const std::vector<int32_t>& pixel_of_cloud = cloud->pixel_index;
  for (int32_t i : robot->removed_index) out.pixel_label[pixel_of_cloud[i]] = kLabelRobot;
  std::vector<int32_t> pixel_of_robot_kept(robot->kept_index.size());
  for (size_t i = 0; i < robot->kept_index.size(); ++i) {
    pixel_of_robot_kept[i] = pixel_of_cloud[robot->kept_index[i]];
    out.pixel_label[pixel_of_robot_kept[i]] = kLabelOutsideWorkspace;
  }
  std::vector<int32_t> pixel_of_crop(crop->kept_index.size());
  for (size_t i = 0; i < crop->kept_index.size(); ++i) {
    pixel_of_crop[i] = pixel_of_robot_kept[crop->kept_index[i]];
  }

  t = Clock::now();
  absl::StatusOr<TablePlaneResult> table = FindTablePlane(crop->kept_B, viewpoint_B, options.table);
  if (!table.ok()) return table.status();
  out.times.table_ms = MsSince(t);
  out.table_B = table->table_B;
  out.num_table_points = int64_t(table->table_index.size());
  out.num_below_table = int64_t(table->below_index.size());
  out.num_object_points = table->above_B.rows();
  for (int32_t i : table->table_index) out.pixel_label[pixel_of_crop[i]] = kLabelTable;
  for (int32_t i : table->below_index) out.pixel_label[pixel_of_crop[i]] = kLabelBelowTable;
  std::vector<int32_t> pixel_of_object(table->above_index.size());
  for (size_t i = 0; i < table->above_index.size(); ++i) {
    pixel_of_object[i] = pixel_of_crop[table->above_index[i]];
  }

  t = Clock::now();
  absl::StatusOr<ClusterResult> clusters = ExtractClusters(table->above_B, options.clusters);
  if (!clusters.ok()) return clusters.status();
  out.times.cluster_ms = MsSince(t);
  out.num_unclustered = int64_t(clusters->unclustered_index.size());
  for (int32_t i : clusters->unclustered_index) {
    out.pixel_label[pixel_of_object[i]] = kLabelUnclustered;
  }
  for (size_t c = 0; c < clusters->clusters.size(); ++c) {
    for (int32_t i : clusters->clusters[c].index) out.pixel_label[pixel_of_object[i]] = int32_t(c);
  }

  if (options.select_target) {
    t = Clock::now();
    const PointCloud table_points_B = SelectRows(crop->kept_B, table->table_index);
    absl::StatusOr<TargetResult> target =
        SelectTarget(table->above_B, *clusters, table_points_B, viewpoint_B, options.target);
    if (!target.ok()) return target.status();
    out.times.target_ms = MsSince(t);
    out.target = *std::move(target);
    out.has_target = true;
  }
  out.objects_B = std::move(table->above_B);
  out.clusters = std::move(clusters->clusters);
  out.times.total_ms = MsSince(start);
  return out;
}

}  // namespace scn::perception
