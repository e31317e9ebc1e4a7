#include "core/planning/cloud_grasps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/common/random.h"
#include "core/geometry/voxel_key.h"

namespace scn::planning {
namespace {

// Points of the cloud bucketed by voxel, for neighbour queries within one
// cell size.
class VoxelHash {
 public:
  VoxelHash(const float* p, int64_t n, double cell) : p_(p), cell_(cell) {
    for (int64_t i = 0; i < n; ++i)
      cells_[VoxelKey(Cell(i, 0), Cell(i, 1), Cell(i, 2))].push_back(i);
  }
  // Indices within `radius` (<= cell) of point i, into `out`.
  void Near(int64_t i, double radius, std::vector<int64_t>* out) const {
    out->clear();
    const Vec3 pi = P(i);
    const int64_t cx = Cell(i, 0), cy = Cell(i, 1), cz = Cell(i, 2);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(VoxelKey(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (int64_t j : it->second)
            if (j != i && (P(j) - pi).squaredNorm() <= radius * radius) out->push_back(j);
        }
  }
  Vec3 P(int64_t i) const { return Vec3(p_[3 * i], p_[3 * i + 1], p_[3 * i + 2]); }

 private:
  int64_t Cell(int64_t i, int k) const {
    return static_cast<int64_t>(std::floor(p_[3 * i + k] / cell_));
  }
  const float* p_;
  double cell_;
  std::unordered_map<int64_t, std::vector<int64_t>> cells_;
};

// The gripper's solid parts as boxes in H: each finger the bounding box of
// its published collision boxes (panda::kFingerBoxes) at the opening, the
// palm the bounding box of the surface cloud's points outside the fingers;
// and, for the closing, each of the left finger's boxes on its own (the
// right finger's are the same turned by pi about z).
struct GripperBoxes {
  Aabb box[3];  // palm, left finger, right finger
  std::vector<Aabb> left_parts;
  GripperBoxes(const PointCloud& cloud_H, double opening) {
    for (auto& b : box) {
      b.min = Vec3::Constant(1e9);
      b.max = Vec3::Constant(-1e9);
    }
    for (const panda::BoxSpec& spec : panda::kFingerBoxes) {
      Aabb part{Vec3::Constant(1e9), Vec3::Constant(-1e9)};
      const Mat3 R = (Eigen::AngleAxisd(spec.rpy[2], Vec3::UnitZ()) *
                      Eigen::AngleAxisd(spec.rpy[1], Vec3::UnitY()) *
                      Eigen::AngleAxisd(spec.rpy[0], Vec3::UnitX()))
                         .toRotationMatrix();
      for (int corner = 0; corner < 8; ++corner) {
        Vec3 d;
        for (int k = 0; k < 3; ++k) d[k] = ((corner >> k) & 1 ? 0.5 : -0.5) * spec.size[k];
        const Vec3 p_F = Vec3(spec.center[0], spec.center[1], spec.center[2]) + R * d;
        // Left finger frame at (0, opening/2, z0); the right one turned by pi about z.
        const Vec3 left(p_F.x(), p_F.y() + opening / 2, p_F.z() + panda::kFingerOriginZ);
        const Vec3 right(-p_F.x(), -p_F.y() - opening / 2, p_F.z() + panda::kFingerOriginZ);
        Grow(1, left);
        Grow(2, right);
        part.min = part.min.cwiseMin(left);
        part.max = part.max.cwiseMax(left);
      }
      left_parts.push_back(part);
    }
    for (Eigen::Index i = 0; i < cloud_H.rows(); ++i) {
      const Vec3 p = cloud_H.row(i).cast<double>().transpose();
      if (!In(box[1], p, 1e-3) && !In(box[2], p, 1e-3)) Grow(0, p);
    }
  }
  // Inside the palm or a finger, anywhere on the approach: the boxes swept
  // back along -z by `sweep` (the pre-grasp lies sweep behind the grasp on
  // hand z; 0: at the grasp only).
  bool Contains(const Vec3& p_H, double sweep) const {
    for (Aabb b : box) {
      b.min.z() -= sweep;
      if (In(b, p_H)) return true;
    }
    return false;
  }
  // How far the left finger travels (m, toward -y) before a part's inner
  // face reaches p_H; infinity when no part's x-z footprint holds it or it
  // lies behind the finger. The right finger: pass (-x, -y, z).
  double LeftTravelTo(const Vec3& p_H) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Aabb& b : left_parts) {
      if (p_H.x() <= b.min.x() || p_H.x() >= b.max.x() || p_H.z() <= b.min.z() ||
          p_H.z() >= b.max.z() || p_H.y() > b.min.y())
        continue;
      best = std::min(best, b.min.y() - p_H.y());
    }
    return best;
  }

 private:
  void Grow(int k, const Vec3& p) {
    box[k].min = box[k].min.cwiseMin(p);
    box[k].max = box[k].max.cwiseMax(p);
  }
  static bool In(const Aabb& b, const Vec3& p, double margin = 0) {
    return (p.array() > b.min.array() - margin).all() && (p.array() < b.max.array() + margin).all();
  }
};

// Whether a finger closing at X_BH from `opening` meets one of `scene`'s
// points before the target, whose points each finger first meets after
// target_l and target_r (each finger's least travel to a point in its
// parts' footprints, as the simulated and a real finger stop at the first
// thing they meet). Each finger travels half the opening at most.
bool ClosesOnScene(const Pose& X_BH, const GripperBoxes& boxes, const std::vector<Vec3>& scene,
                   double opening, double target_l, double target_r) {
  const Pose X_HB = X_BH.inverse();
  const double left = std::min(target_l, opening / 2), right = std::min(target_r, opening / 2);
  for (const Vec3& q : scene) {
    const Vec3 p = X_HB * q;
    if (boxes.LeftTravelTo(p) < left || boxes.LeftTravelTo(Vec3(-p.x(), -p.y(), p.z())) < right)
      return true;
  }
  return false;
}

double Angle(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0));
}

}  // namespace

absl::StatusOr<std::vector<CloudGrasp>> SampleCloudGrasps(
    const float* points_B, const float* normals_B, int64_t n, const PointCloud& gripper_cloud_H,
    const CloudGraspOptions& o, uint64_t seed, CloudGraspStats* stats, const ScenePoints* scene) {
  if (points_B == nullptr || normals_B == nullptr || n < 2) {
    return absl::InvalidArgumentError("SampleCloudGrasps: need at least 2 points with normals");
  }
  if (gripper_cloud_H.rows() == 0) {
    return absl::InvalidArgumentError("SampleCloudGrasps: empty gripper cloud");
  }
  if (o.num_candidates < 0 || o.max_attempts < 0 || o.approach_angles < 1 ||
      o.approaches_per_pair < 1 || !(o.friction_cone_deg >= 0 && o.friction_cone_deg < 90) ||
      !(o.min_width >= 0 && o.max_width > o.min_width && o.max_width <= o.opening) ||
      !(o.opening > 0 && o.opening <= panda::kMaxOpening) || !(o.pregrasp_offset >= 0) ||
      !(o.standoff_step > 0) || !(o.min_contact_height >= 0) || !(o.max_standoff >= 0 && o.max_standoff < 1.0) ||
      !(o.touch_tolerance >= 0 && o.touch_tolerance < 0.05) ||
      !(o.measured_side_clearance >= 0 && o.measured_side_clearance < o.opening / 2) ||
      !std::isfinite(o.table_z) || !std::isfinite(o.max_approach_elevation_deg) ||
      o.measured_points < 0 || o.measured_points > n) {
    return absl::InvalidArgumentError(
        "SampleCloudGrasps: bad options (counts >= 0 and approach counts >= 1, cone in [0, 90) "
        "degrees, 0 <= min_width < max_width <= opening <= 0.08 m, positive standoff step, "
        "0 <= measured_points <= n, touch_tolerance in [0, 0.05) m, measured_side_clearance in "
        "[0, opening / 2))");
  }
  for (int64_t i = 0; i < 3 * n; ++i) {
    if (!std::isfinite(points_B[i]) || !std::isfinite(normals_B[i])) {
      return absl::InvalidArgumentError("SampleCloudGrasps: non-finite value in row " +
                                        std::to_string(i / 3));
    }
  }
  std::vector<Vec3> normals(n);
  for (int64_t i = 0; i < n; ++i) {
    normals[i] = Vec3(normals_B[3 * i], normals_B[3 * i + 1], normals_B[3 * i + 2]);
    if (normals[i].norm() < 1e-9) {
      return absl::InvalidArgumentError("SampleCloudGrasps: zero normal in row " +
                                        std::to_string(i));
    }
    normals[i].normalize();
  }
  const VoxelHash hash(points_B, n, o.max_width);
  // The scene points a closing finger can meet: within the target's extent
  // plus the gripper's reach (the fingers' footprints lie within 0.15 m of
  // the hand's origin, which lies within kPadReach + max_standoff of the
  // target's points).
  if (scene != nullptr && (scene->n < 0 || (scene->n > 0 && scene->points_B == nullptr)))
    return absl::InvalidArgumentError("SampleCloudGrasps: scene points missing");
  std::vector<Vec3> nearby;
  if (o.closing_clear_of_scene && scene != nullptr && scene->n > 0) {
    Vec3 lo = hash.P(0), hi = lo;
    for (int64_t i = 1; i < n; ++i) {
      lo = lo.cwiseMin(hash.P(i));
      hi = hi.cwiseMax(hash.P(i));
    }
    const Vec3 pad = Vec3::Constant(0.15 + kPadReach + o.max_standoff);
    for (int64_t k = 0; k < scene->n; ++k) {
      const Vec3 q(scene->points_B[3 * k], scene->points_B[3 * k + 1], scene->points_B[3 * k + 2]);
      if (!q.allFinite())
        return absl::InvalidArgumentError("SampleCloudGrasps: non-finite scene point " +
                                          std::to_string(k));
      if (((q - lo).array() >= -pad.array()).all() && ((hi - q).array() >= -pad.array()).all())
        nearby.push_back(q);
    }
  }
  const GripperBoxes boxes(gripper_cloud_H, o.opening);
  const double cone = o.friction_cone_deg * M_PI / 180;
  const double max_up = std::sin(o.max_approach_elevation_deg * M_PI / 180);
  const double z_min = o.table_z + o.table_clearance;
  const int64_t first_pool = o.measured_points > 0 ? o.measured_points : n;
  // No allowed approach puts the pads on a contact this low: the fingers
  // reach kPadReach past the TCP and must stay table_clearance above it.
  const double min_contact_z = z_min + o.min_contact_height;
  auto reachable = [&](int64_t k) { return hash.P(k).z() >= min_contact_z; };
  const int attempts = o.max_attempts > 0 ? o.max_attempts : 20 * o.num_candidates;
  Rng rng(seed);
  CloudGraspStats counts;
  std::vector<CloudGrasp> out;
  std::vector<int64_t> near, good;
  std::vector<double> good_angle;

  // True when no target point lies in the palm or a finger at X_BH, nor
  // (sweep_target) anywhere on the approach from the pre-grasp. With
  // predict_pad_contacts, also where each finger first touches the cloud
  // as it closes from `opening` (the least travel to a point in a part's
  // footprint, each finger on its own as the gripper's fingers move): both
  // must touch, the point touched must face the finger within the cone,
  // and at least one of them be measured. With scene points near, each
  // finger's least travel to the target is kept for ClosesOnScene.
  struct Touch {
    int64_t left = -1, right = -1;
    double width = 0, angle = 0;
    double travel_l = std::numeric_limits<double>::infinity(), travel_r = travel_l;
  };
  const double sweep = o.sweep_target ? o.pregrasp_offset : 0.0;
  // A row of the inferred surface (at or past measured_points).
  auto inferred = [&](int64_t row) { return o.measured_points > 0 && row >= o.measured_points; };
  std::vector<double> travel_to_l, travel_to_r;  // per point, reused across calls
  const bool travels = o.predict_pad_contacts || !nearby.empty();
  auto free_of_target = [&](const Pose& X_BH, Touch* touch) {
    const Pose X_HB = X_BH.inverse();
    double& travel_l = touch->travel_l;
    double& travel_r = touch->travel_r;
    if (o.predict_pad_contacts) {
      travel_to_l.resize(n);
      travel_to_r.resize(n);
    }
    for (int64_t i = 0; i < n; ++i) {
      const Vec3 p = X_HB * hash.P(i);
      if (boxes.Contains(p, sweep)) return false;
      if (!travels) continue;
      const double tl = boxes.LeftTravelTo(p);
      const double tr = boxes.LeftTravelTo(Vec3(-p.x(), -p.y(), p.z()));
      if (o.predict_pad_contacts) travel_to_l[i] = tl, travel_to_r[i] = tr;
      if (tl < travel_l) travel_l = tl, touch->left = i;
      if (tr < travel_r) travel_r = tr, touch->right = i;
    }
    if (!o.predict_pad_contacts) return true;
    // Each finger travels at most half the opening, to the centre.
    if (touch->left < 0 || touch->right < 0 || travel_l > o.opening / 2 ||
        travel_r > o.opening / 2)
      return false;
    // Each first touch must face its finger within the cone. The grasp's
    // angle is the worst over every point within touch_tolerance of either
    // touch: the pad meets the true surface's outermost point, which the
    // cloud places only to a few millimetres, and an edge (a rim, a corner)
    // shows as neighbours whose normals turn away.
    const Vec3 y_B = X_BH.linear().col(1);
    auto off_axis = [&](int64_t i, const Vec3& toward_finger) {
      const double a = Angle(normals[i], toward_finger);
      return o.oriented_normals ? a : std::min(a, M_PI - a);
    };
    if (off_axis(touch->left, y_B) > cone || off_axis(touch->right, -y_B) > cone) return false;
    touch->angle = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (travel_to_l[i] <= travel_l + o.touch_tolerance)
        touch->angle = std::max(touch->angle, off_axis(i, y_B));
      if (travel_to_r[i] <= travel_r + o.touch_tolerance)
        touch->angle = std::max(touch->angle, off_axis(i, -y_B));
    }
    touch->width = o.opening - travel_l - travel_r;
    return touch->width > o.min_width && !(inferred(touch->left) && inferred(touch->right));
  };

  for (int a = 0; a < attempts && static_cast<int>(out.size()) < o.num_candidates; ++a) {
    const int64_t i = rng.UniformInt(0, first_pool - 1);
    ++counts.first_contacts;
    if (!reachable(i)) {
      ++counts.too_low;
      continue;
    }
    const Vec3 p1 = hash.P(i);
    hash.Near(i, o.max_width, &near);
    good.clear();
    good_angle.clear();
    for (int64_t j : near) {
      const Vec3 axis = hash.P(j) - p1;
      const double w = axis.norm();
      if (w <= o.min_width || w >= o.max_width || !reachable(j)) continue;
      double a1 = Angle(axis, -normals[i]), a2 = Angle(-axis, -normals[j]);
      if (!o.oriented_normals) {
        a1 = std::min(a1, M_PI - a1);
        a2 = std::min(a2, M_PI - a2);
      }
      if (a1 <= cone && a2 <= cone) {
        good.push_back(j);
        good_angle.push_back(std::max(a1, a2));
      }
    }
    if (good.empty()) {
      ++counts.no_partner;
      continue;
    }
    ++counts.pairs;
    const size_t pick =
        static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(good.size()) - 1));
    const Vec3 p2 = hash.P(good[pick]);
    const Vec3 y = (p2 - p1).normalized();
    // The hand's centre on the closing axis: the contacts' midpoint, or,
    // when p2 is inferred and measured_side_clearance is set, shifted
    // toward p2 so that p1's pad clears p1 by that much only and the
    // guessed side gets the rest of the opening.
    Vec3 c = 0.5 * (p1 + p2);
    const bool p2_inferred = inferred(good[pick]);
    if (p2_inferred && o.measured_side_clearance > 0) {
      // Each finger closes to the hand's centre at most: the centre stays
      // between the contacts (kCentreMargin inside p2), or the guessed
      // side's finger would close on nothing.
      constexpr double kCentreMargin = 0.005;  // m
      const double w = (p2 - p1).norm();
      const double spare = 0.5 * (o.opening - w);
      c += std::clamp(std::min(spare - o.measured_side_clearance, 0.5 * w - kCentreMargin), 0.0,
                      1.0) *
           y;
    }
    // Two unit vectors orthogonal to the axis span the approach circle.
    const Vec3 u = (std::abs(y.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX()).cross(y).normalized();
    const Vec3 v = y.cross(u);
    double start = rng.Uniform(0, 2 * M_PI);
    if (o.downward_first) {
      // -z projected on the approach plane (u, v); none for a vertical axis.
      const double du = -u.z(), dv = -v.z();
      if (std::hypot(du, dv) > 1e-6) start = std::atan2(dv, du);
    }
    int kept = 0;
    for (int k = 0; k < o.approach_angles && kept < o.approaches_per_pair; ++k) {
      const double phi = start + 2 * M_PI * k / o.approach_angles;
      const Vec3 approach = std::cos(phi) * u + std::sin(phi) * v;
      ++counts.approaches;
      if (approach.z() > max_up) {  // from below
        ++counts.from_below;
        continue;
      }
      bool above_table_once = false, kept_one = false, closes_on_scene = false;
      for (double s = 0; s <= o.max_standoff + 1e-12; s += o.standoff_step) {
        const Pose X_BH = GraspPose(c - s * approach, y, approach);
        const Pose X_BP = PreGraspPose(X_BH, o.pregrasp_offset);
        if (!AboveTable(gripper_cloud_H, X_BH, z_min) ||
            !AboveTable(gripper_cloud_H, X_BP, z_min)) {
          continue;
        }
        above_table_once = true;
        Touch touch;
        if (!free_of_target(X_BH, &touch)) continue;
        if (!nearby.empty() &&
            ClosesOnScene(X_BH, boxes, nearby, o.opening, touch.travel_l, touch.travel_r)) {
          closes_on_scene = true;
          continue;
        }
        kept_one = true;
        CloudGrasp g;
        g.X_BH = X_BH;
        g.X_BH_pregrasp = X_BP;
        g.width = (p2 - p1).norm();
        g.standoff = s;
        g.antipodal_angle = good_angle[pick];
        g.contact1_B = p1;
        g.contact2_B = p2;
        // The hand's y runs from p1 to p2, and the left finger closes from
        // +y: it meets p2, the right finger p1.
        g.touch1_B = p2;
        g.touch2_B = p1;
        g.inferred_contact = g.touch1_inferred = p2_inferred;
        if (o.predict_pad_contacts) {
          g.width = touch.width;
          g.antipodal_angle = touch.angle;
          g.touch1_B = hash.P(touch.left);
          g.touch2_B = hash.P(touch.right);
          g.touch1_inferred = inferred(touch.left);
          g.touch2_inferred = inferred(touch.right);
          g.inferred_contact = g.touch1_inferred || g.touch2_inferred;
        }
        out.push_back(g);
        ++kept;
        break;
      }
      if (!kept_one)
        ++(closes_on_scene    ? counts.closes_on_scene
           : above_table_once ? counts.into_target
                              : counts.below_table);
      if (static_cast<int>(out.size()) >= o.num_candidates) break;
    }
  }
  if (stats != nullptr) *stats = counts;
  return out;
}

}  // namespace scn::planning
