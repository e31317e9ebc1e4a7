#include "core/perception/perceive.h"

#include <time.h>

#include <chrono>

namespace scn::perception {
namespace {

// Wall clock and this thread's CPU clock together.
class StageTimer {
 public:
  StageTimer() { Restart(); }
  void Restart() {
    wall_ = std::chrono::steady_clock::now();
    cpu_ = ThreadCpuMs();
  }
  // Writes the time since the last Restart and restarts.
  void Lap(double* wall_ms, double* cpu_ms) {
    *wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_)
                   .count();
    *cpu_ms = ThreadCpuMs() - cpu_;
    Restart();
  }

 private:
  static double ThreadCpuMs() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
  }
  std::chrono::steady_clock::time_point wall_;
  double cpu_ = 0;
};

}  // namespace

absl::StatusOr<PerceptionResult> Perceive(const DepthFrame& frame,
                                          const panda::LinkCollisionModel& model,
                                          const PerceptionOptions& options) {
  StageTimer total, t;
  PerceptionResult out;
  StageTimes& wall = out.times;
  StageTimes& cpu = out.cpu_times;
  const Vec3 viewpoint_B = frame.X_BC.translation();

  absl::StatusOr<DepthToCloudResult> cloud = DepthToCloud(frame, options.cloud);
  if (!cloud.ok()) return cloud.status();
  t.Lap(&wall.cloud_ms, &cpu.cloud_ms);
  out.num_pixels = cloud->num_pixels;
  out.num_points = cloud->num_points();
  out.pixel_label.assign(size_t(out.num_pixels), kLabelNoReturn);

  t.Restart();
  absl::StatusOr<RobotFilterResult> robot = RemoveRobot(
      cloud->cloud_B, frame.q, frame.finger_opening_m, model, options.robot);
  if (!robot.ok()) return robot.status();
  t.Lap(&wall.robot_ms, &cpu.robot_ms);
  out.num_robot_points = robot->num_removed();
  out.robot_points_per_link = robot->removed_per_link;

  t.Restart();
  absl::StatusOr<WorkspaceCropResult> crop = CropToWorkspace(robot->kept_B, options.workspace);
  if (!crop.ok()) return crop.status();
  t.Lap(&wall.crop_ms, &cpu.crop_ms);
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

  t.Restart();
  absl::StatusOr<TablePlaneResult> table = FindTablePlane(crop->kept_B, viewpoint_B, options.table);
  if (!table.ok()) return table.status();
  t.Lap(&wall.table_ms, &cpu.table_ms);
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

  t.Restart();
  absl::StatusOr<ClusterResult> clusters = ExtractClusters(table->above_B, options.clusters);
  if (!clusters.ok()) return clusters.status();
  out.num_merged_clusters =
      MergeStackedClusters(table->above_B, table->table_B, options.merge, &*clusters);
  t.Lap(&wall.cluster_ms, &cpu.cluster_ms);
  out.num_unclustered = int64_t(clusters->unclustered_index.size());
  for (int32_t i : clusters->unclustered_index) {
    out.pixel_label[pixel_of_object[i]] = kLabelUnclustered;
  }
  for (size_t c = 0; c < clusters->clusters.size(); ++c) {
    for (int32_t i : clusters->clusters[c].index) out.pixel_label[pixel_of_object[i]] = int32_t(c);
  }

  if (options.select_target) {
    t.Restart();
    const PointCloud table_points_B = SelectRows(crop->kept_B, table->table_index);
    absl::StatusOr<TargetResult> target =
        SelectTarget(table->above_B, *clusters, table_points_B, viewpoint_B, options.target);
    if (!target.ok()) return target.status();
    t.Lap(&wall.target_ms, &cpu.target_ms);
    out.target = *std::move(target);
    out.has_target = true;
  }
  out.objects_B = std::move(table->above_B);
  out.clusters = std::move(clusters->clusters);
  total.Lap(&wall.total_ms, &cpu.total_ms);
  return out;
}

}  // namespace scn::perception
