#include "core/planning/table_plane_scorer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "core/common/parallel_for.h"
#include "core/common/status.h"
#include "core/geometry/mesh_properties.h"
#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"

namespace scn::planning {
namespace {

constexpr int kJ = panda::kNumJoints;

// One point of a link's shape in its link frame and the radius around it:
// a capsule's end (its lowest point is an end less the radius), a box's
// corner (radius 0).
struct ShapePoint {
  Vec3 p_L;
  double radius;
};
struct LinkPoints {
  int frame;  // the forward-kinematics frame carrying the link
  std::vector<ShapePoint> points;
  // A sphere holding the whole shape: a link whose sphere is above the
  // plane is skipped with one row product.
  Vec3 center_L = Vec3::Zero();
  double radius = 0;
};

std::array<LinkPoints, panda::kNumLearnedLinks> BuildLinkPoints() {
  const panda::LinkCollisionModel model = panda::LinkCollisionModel::BuiltIn();
  std::array<LinkPoints, panda::kNumLearnedLinks> out;
  for (int k = 0; k < panda::kNumLearnedLinks; ++k) {
    const panda::Link link = panda::kLearnedLinks[k];
    out[k].frame = panda::LinkFrameIndex(link);
    const panda::LinkShape& shape = model.shape(link);
    for (const panda::Capsule& c : shape.capsules) {
      out[k].points.push_back({c.p0_L, c.radius});
      out[k].points.push_back({c.p1_L, c.radius});
    }
    for (const panda::Box& b : shape.boxes) {
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 s((corner & 1) ? 0.5 : -0.5, (corner & 2) ? 0.5 : -0.5,
                     (corner & 4) ? 0.5 : -0.5);
        out[k].points.push_back({b.X_LBx * s.cwiseProduct(b.size), 0.0});
      }
    }
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (const ShapePoint& p : out[k].points) {
      lo = lo.cwiseMin(p.p_L);
      hi = hi.cwiseMax(p.p_L);
    }
    out[k].center_L = 0.5 * (lo + hi);
    for (const ShapePoint& p : out[k].points)
      out[k].radius = std::max(out[k].radius, (p.p_L - out[k].center_L).norm() + p.radius);
  }
  return out;
}

const std::array<LinkPoints, panda::kNumLearnedLinks>& Links() {
  static const auto* links = new std::array<LinkPoints, panda::kNumLearnedLinks>(BuildLinkPoints());
  return *links;
}

// Bit per learned link below the plane, for each of n configurations
// (forward kinematics one configuration at a time, on the shared pool: no
// batch of frames is ever held).
std::vector<uint32_t> BelowPerConfiguration(const double* joints, int64_t n,
                                            const double* openings, int64_t num_openings,
                                            const TablePlane& plane) {
  std::vector<uint32_t> below(static_cast<size_t>(n), 0);
  const bool per_config = num_openings == n && n > 1;
  const double one = num_openings > 0 ? openings[0] : panda::kMaxOpening;
  ParallelFor(n, GrainFor(n, 0, 64), 0, [&](int64_t b, int64_t e) {
    Pose X_BF[panda::kNumFrames];
    for (int64_t i = b; i < e; ++i) {
      panda::ForwardKinematics(joints + kJ * i, per_config ? openings[i] : one, X_BF);
      below[i] = LinksBelowTable(X_BF, plane);
    }
  });
  return below;
}

// Each rollout's first check below the plane (-1: none), its checks those
// every layer scores (TrajectoryCheck), stopping at the first.
std::vector<int32_t> FirstChecksBelow(const RobotTrajectories& query, const TablePlane& plane) {
  const int64_t R = query.num_rollouts;
  const int C = query.checks_per_segment;
  std::vector<const float*> starts(static_cast<size_t>(R));
  const float* row = query.joints;
  for (int64_t r = 0; r < R; ++r) {
    starts[r] = row;
    row += static_cast<size_t>(query.waypoint_counts[r] + 1) * kJ;
  }
  std::vector<int32_t> first(static_cast<size_t>(R), -1);
  ParallelFor(R, GrainFor(R, 0, 4), 0, [&](int64_t b, int64_t e) {
    Pose X_BF[panda::kNumFrames];
    double q[kJ];
    for (int64_t r = b; r < e; ++r) {
      const float* w = starts[r];
      int32_t k = 0;
      for (int32_t seg = 0; seg < query.waypoint_counts[r] && first[r] < 0; ++seg, w += kJ) {
        for (int s = 1; s <= C; ++s, ++k) {
          TrajectoryCheck(w, w + kJ, s, C, q);
          panda::ForwardKinematics(q, query.opening, X_BF);
          if (LinksBelowTable(X_BF, plane) != 0) {
            first[r] = k;
            break;
          }
        }
      }
    }
  });
  return first;
}

}  // namespace

std::optional<TablePlane> TablePlane::FromCloud(const std::vector<float>& table_B, double z_B) {
  if (table_B.size() < 3 || !std::isfinite(z_B)) return std::nullopt;
  const Eigen::Map<const PointCloud> cloud(table_B.data(),
                                           static_cast<Eigen::Index>(table_B.size() / 3), 3);
  if (!cloud.allFinite()) return std::nullopt;
  const Aabb bounds = ComputeBounds(cloud);
  TablePlane plane;
  plane.z_B = z_B;
  plane.min_x_B = bounds.min.x();
  plane.max_x_B = bounds.max.x();
  plane.min_y_B = bounds.min.y();
  plane.max_y_B = bounds.max.y();
  return plane;
}

uint32_t LinksBelowTable(const Pose* X_BF, const TablePlane& plane) {
  const double z_limit = plane.z_B - plane.tolerance_m;
  uint32_t bits = 0;
  const auto& links = Links();
  for (int k = 0; k < panda::kNumLearnedLinks; ++k) {
    const Pose& X_BL = X_BF[links[k].frame];
    const auto R_z = X_BL.linear().row(2);
    const double t_z = X_BL.translation().z();
    if (R_z.dot(links[k].center_L) + t_z - links[k].radius >= z_limit) continue;
    for (const ShapePoint& s : links[k].points) {
      // The height first: most points are far above, and it is one row.
      if (R_z.dot(s.p_L) + t_z - s.radius >= z_limit) continue;
      const Vec3 p_B = X_BL * s.p_L;
      if (p_B.x() < plane.min_x_B - s.radius || p_B.x() > plane.max_x_B + s.radius ||
          p_B.y() < plane.min_y_B - s.radius || p_B.y() > plane.max_y_B + s.radius) {
        continue;
      }
      bits |= 1u << k;
      break;
    }
  }
  return bits;
}

absl::Status TablePlaneScorer::ScoreConfigurations(const ConfigurationQuery& query,
                                                   RobotResult* result) const {
  SCN_RETURN_IF_ERROR(inner()->ScoreConfigurations(query, result));
  if (!plane_ || query.num_configs == 0) return absl::OkStatus();
  const std::vector<uint32_t> below = BelowPerConfiguration(
      query.joints, query.num_configs, query.openings, query.num_openings, *plane_);
  int64_t hits = 0;
  for (int64_t i = 0; i < query.num_configs; ++i) {
    if (below[i] == 0) continue;
    ++hits;
    result->probabilities[i] = 1.f;
    result->out_of_volume[i] = 0;
    if (!query.return_links || result->num_links == 0) continue;
    for (int k = 0; k < panda::kNumLearnedLinks && k < result->num_links; ++k) {
      if ((below[i] >> k & 1u) == 0) continue;
      const size_t at = static_cast<size_t>(i) * result->num_links + k;
      result->link_probabilities[at] = 1.f;
      if (at < result->link_out_of_volume.size()) result->link_out_of_volume[at] = 0;
    }
  }
  below_ += hits;
  return absl::OkStatus();
}

absl::Status TablePlaneScorer::ScoreTrajectories(const TrajectoryScoringQuery& query,
                                                 TrajectoryResult* result) const {
  if (!plane_) return inner()->ScoreTrajectories(query, result);
  const int C = query.checks_per_segment;
  const int64_t R = query.num_rollouts;
  if (R < 0 || C < 1 || (R > 0 && (query.joints == nullptr || query.waypoint_counts == nullptr)))
    return inner()->ScoreTrajectories(query, result);  // the inner scorer's error
  for (int64_t r = 0; r < R; ++r)
    if (query.waypoint_counts[r] < 0) return inner()->ScoreTrajectories(query, result);
  // Each rollout's first check below the plane, and the waypoints the
  // inner scorer needs: through the segment holding it.
  const std::vector<int32_t> plane_first = FirstChecksBelow(query, *plane_);
  std::vector<int32_t> counts(query.waypoint_counts, query.waypoint_counts + R);
  for (int64_t r = 0; r < R; ++r)
    if (plane_first[r] >= 0) counts[r] = plane_first[r] / C + 1;
  const bool any = std::any_of(plane_first.begin(), plane_first.end(),
                               [](int32_t k) { return k >= 0; });
  if (!any) return inner()->ScoreTrajectories(query, result);

  // The rollouts cut after the segment of their first check below the
  // plane, rows packed back to back again.
  std::vector<float> joints;
  {
    const float* row = query.joints;
    for (int64_t r = 0; r < R; ++r) {
      joints.insert(joints.end(), row, row + static_cast<size_t>(counts[r] + 1) * kJ);
      row += static_cast<size_t>(query.waypoint_counts[r] + 1) * kJ;
    }
  }
  TrajectoryScoringQuery cut = query;
  cut.joints = joints.data();
  cut.waypoint_counts = counts.data();
  cut.return_step_probabilities = true;  // to take max_probability before the plane's check
  TrajectoryResult inner_result;
  SCN_RETURN_IF_ERROR(inner()->ScoreTrajectories(cut, &inner_result));

  TrajectoryResult out;
  out.first_collision.assign(R, -1);
  out.cause.assign(R, static_cast<uint8_t>(CollisionCause::kNone));
  out.max_probability.assign(R, 0.f);
  out.checks_scored = inner_result.checks_scored;
  out.kinematics_seconds = inner_result.kinematics_seconds;
  out.scoring_seconds = inner_result.scoring_seconds;
  size_t step = 0;
  int64_t hits = 0;
  for (int64_t r = 0; r < R; ++r) {
    const int32_t inner_first = inner_result.first_collision[r];
    const int64_t inner_steps =
        inner_first >= 0 ? inner_first + 1 : static_cast<int64_t>(counts[r]) * C;
    int64_t keep = inner_steps;  // step probabilities of this rollout to keep
    const bool plane_hit =
        plane_first[r] >= 0 && (inner_first < 0 || plane_first[r] <= inner_first);
    if (plane_hit) {
      ++hits;
      out.first_collision[r] = plane_first[r];
      out.cause[r] = static_cast<uint8_t>(CollisionCause::kScene);
      keep = plane_first[r] + 1;
      float max_p = 0.f;
      for (int64_t k = 0; k < plane_first[r]; ++k)
        max_p = std::max(max_p, inner_result.step_probabilities[step + k]);
      out.max_probability[r] = max_p;
    } else {
      out.first_collision[r] = inner_first;
      out.cause[r] = inner_result.cause[r];
      out.max_probability[r] = inner_result.max_probability[r];
    }
    if (query.return_step_probabilities) {
      out.step_probabilities.insert(out.step_probabilities.end(),
                                    inner_result.step_probabilities.begin() + step,
                                    inner_result.step_probabilities.begin() + step + keep);
      // The plane's check itself: it collides whatever the checker said.
      if (plane_hit) out.step_probabilities.back() = 1.f;
    }
    step += static_cast<size_t>(inner_steps);
  }
  below_ += hits;
  *result = std::move(out);
  return absl::OkStatus();
}

}  // namespace scn::planning
