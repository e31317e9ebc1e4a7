#include "core/planning/placement.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "core/common/random.h"
#include "core/common/status.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/voxel_key.h"
#include "core/planning/gripper.h"

namespace scn::planning {

absl::StatusOr<std::vector<Placement>> SelectPlacements(
    const ConfigurationScorer& scorer, const panda::JointVector& q_now, const ObjectHandle& held,
    const Pose& X_HO, const Pose& X_BO_rest, double opening, const PlacementOptions& o,
    uint64_t seed, PlacementStats* stats_out, const PlacementScene* scene) {
  if (o.num_samples < 1 || o.max_candidates < 1 || o.num_random_seeds < 0 || o.max_results < 1 ||
      !(o.max_lift >= 0) || !(o.min_distance >= 0) || !(o.edge_margin >= 0) ||
      !(o.clearance_m >= 0) ||
      (scene != nullptr && (scene->n < 0 || (scene->n > 0 && scene->points_B == nullptr) ||
                            !(scene->object_radius_m >= 0)))) {
    return absl::InvalidArgumentError(
        "SelectPlacements: num_samples, max_candidates, max_results >= 1; seeds, lift, distance, "
        "margin, clearance, the scene's size and object radius >= 0");
  }
  SCN_RETURN_IF_ERROR(
      ValidateThreshold(o.object_pose_threshold, "SelectPlacements", "object_pose_threshold"));
  SCN_RETURN_IF_ERROR(
      ValidateThreshold(o.configuration_threshold, "SelectPlacements", "configuration_threshold"));
  if (!held.valid()) return absl::InvalidArgumentError("SelectPlacements: no held object");
  if (!q_now.allFinite() || !X_HO.matrix().allFinite() || !X_BO_rest.matrix().allFinite()) {
    return absl::InvalidArgumentError("SelectPlacements: non-finite configuration or pose");
  }
  double x0 = o.zone_x_min, x1 = o.zone_x_max, y0 = o.zone_y_min, y1 = o.zone_y_max;
  if (!(x0 < x1) || !(y0 < y1)) {
    x0 = o.table.center_B.x() - o.table.size_x / 2 + o.edge_margin;
    x1 = o.table.center_B.x() + o.table.size_x / 2 - o.edge_margin;
    y0 = o.table.center_B.y() - o.table.size_y / 2 + o.edge_margin;
    y1 = o.table.center_B.y() + o.table.size_y / 2 - o.edge_margin;
    if (!(x0 < x1) || !(y0 < y1)) return absl::InvalidArgumentError("SelectPlacements: empty zone");
  }
  PlacementStats stats;
  Rng rng(seed);
  const Vec3 rest = X_BO_rest.translation();
  // Samples, then sorted by height (the lowest rest on the table soonest).
  std::vector<Vec3> positions;
  positions.reserve(o.num_samples);
  for (int i = 0; i < o.num_samples; ++i) {
    const Vec3 p(rng.Uniform(x0, x1), rng.Uniform(y0, y1), rest.z() + rng.Uniform(0, o.max_lift));
    if ((p.head<2>() - rest.head<2>()).norm() > o.min_distance) positions.push_back(p);
  }
  std::stable_sort(positions.begin(), positions.end(),
                   [](const Vec3& a, const Vec3& b) { return a.z() < b.z(); });
  stats.samples = static_cast<int>(positions.size());
  const int64_t N = static_cast<int64_t>(positions.size());
  std::vector<float> poses(12 * N), p(N);
  std::vector<uint8_t> oov(N);
  for (int64_t i = 0; i < N; ++i) {
    Pose X_BO = X_BO_rest;
    X_BO.translation() = positions[i];
    PoseToRow12(X_BO, &poses[12 * i]);
  }
  if (N > 0)
    SCN_RETURN_IF_ERROR(scorer.ScoreObjectPoses(held, poses.data(), N, p.data(), oov.data()));
  const double thr = o.object_pose_threshold;
  const double arm_thr = o.configuration_threshold;

  // The free samples, lowest first; with a scene, those that keep
  // clearance_m from it (a grid of its points in x-y, searched within the
  // held object's radius plus the clearance) first.
  std::vector<int64_t> order;
  for (int64_t i = 0; i < N; ++i)
    if (p[i] <= thr) order.push_back(i);
  std::vector<uint8_t> clear(N, 0);
  if (o.clearance_m > 0 && scene != nullptr) {  // an empty scene leaves every sample clear
    const double reach = scene->object_radius_m + o.clearance_m;
    const double cell = std::max(reach, 0.01);
    auto cell_of = [cell](double v) { return static_cast<int64_t>(std::floor(v / cell)); };
    std::unordered_map<int64_t, std::vector<int64_t>> grid;
    for (int64_t k = 0; k < scene->n; ++k) {
      const float* q = &scene->points_B[3 * k];
      grid[VoxelKey(cell_of(q[0]), cell_of(q[1]), 0)].push_back(k);
    }
    auto keeps_clear = [&](const Vec3& at) {
      const int64_t cx = cell_of(at.x()), cy = cell_of(at.y());
      for (int64_t dx = -1; dx <= 1; ++dx)
        for (int64_t dy = -1; dy <= 1; ++dy) {
          const auto it = grid.find(VoxelKey(cx + dx, cy + dy, 0));
          if (it == grid.end()) continue;
          for (int64_t k : it->second) {
            const double ex = scene->points_B[3 * k] - at.x();
            const double ey = scene->points_B[3 * k + 1] - at.y();
            if (ex * ex + ey * ey < reach * reach) return false;
          }
        }
      return true;
    };
    for (int64_t i : order) {
      clear[i] = keeps_clear(positions[i]) ? 1 : 0;
      stats.clear += clear[i];
    }
    std::stable_partition(order.begin(), order.end(), [&](int64_t i) { return clear[i] != 0; });
  }

  // IK for the first max_candidates of them, several seeds each.
  const Pose X_OH = X_HO.inverse();
  const Pose X_HT = Gripper::X_HT();
  std::vector<Placement> solutions;
  for (int64_t i : order) {
    if (stats.object_free >= o.max_candidates) break;
    ++stats.object_free;
    Placement pl;
    pl.X_BO = PoseFromRow12(&poses[12 * i]);
    pl.clear = clear[i] != 0;
    const Pose X_BT = pl.X_BO * X_OH * X_HT;
    const size_t first = solutions.size();
    for (int s = 0; s <= o.num_random_seeds; ++s) {
      panda::JointVector seed_q = q_now;
      if (s > 0)
        for (int j = 0; j < panda::kNumJoints; ++j)
          seed_q[j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
      auto ik = panda::SolveIk(X_BT, seed_q, o.ik);
      if (!ik.ok()) continue;
      bool dup = false;
      for (size_t k = first; k < solutions.size() && !dup; ++k)
        dup = (solutions[k].q - ik->q).cwiseAbs().maxCoeff() < o.same_solution;
      if (dup) continue;
      pl.q = ik->q;
      solutions.push_back(pl);
    }
  }
  stats.ik_solutions = static_cast<int>(solutions.size());
  std::vector<Placement> kept;
  if (!solutions.empty()) {
    std::vector<double> q(solutions.size() * panda::kNumJoints);
    for (size_t k = 0; k < solutions.size(); ++k)
      std::copy(solutions[k].q.data(), solutions[k].q.data() + 7, &q[7 * k]);
    ConfigurationQuery query;
    query.joints = q.data();
    query.num_configs = static_cast<int64_t>(solutions.size());
    query.openings = &opening;
    query.num_openings = 1;
    query.held = held;
    query.X_HO = X_HO;
    RobotResult r;
    SCN_RETURN_IF_ERROR(scorer.ScoreConfigurations(query, &r));
    for (size_t k = 0; k < solutions.size(); ++k) {
      if (r.probabilities[k] > arm_thr || r.within_limits[k] == 0 ||
          (!r.self_collision.empty() && r.self_collision[k] != 0)) {
        continue;
      }
      solutions[k].probability = r.probabilities[k];
      kept.push_back(solutions[k]);
    }
  }
  std::stable_sort(kept.begin(), kept.end(), [&](const Placement& a, const Placement& b) {
    if (a.clear != b.clear) return a.clear;
    if (a.X_BO.translation().z() != b.X_BO.translation().z())
      return a.X_BO.translation().z() < b.X_BO.translation().z();
    return (a.q - q_now).norm() < (b.q - q_now).norm();
  });
  stats.free = static_cast<int>(kept.size());
  if (static_cast<int>(kept.size()) > o.max_results) kept.resize(o.max_results);
  if (stats_out != nullptr) *stats_out = stats;
  return kept;
}

}  // namespace scn::planning
