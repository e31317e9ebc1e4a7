// The gripper and release rules (docs/sim.md, "Grasping" and "Release").
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/geometry/polygon2d.h"
#include "core/geometry/pose.h"
#include "core/sim/internal/bodies.h"
#include "core/sim/workcell.h"

namespace scn::sim {
namespace {

constexpr double kFingerStep = 0.00025;       // m of one finger's travel per contact test
constexpr double kMaxFingerSpeed = 0.2;       // m/s, total width
constexpr double kMaxGraspForce = 140.0;      // N, the Franka Hand's peak force
constexpr double kSupportTolerance = 0.0015;  // m: vertices this close to a support carry it
constexpr double kRestResolution = 0.0005;  // m: how close a dropped object ends above its support
constexpr double kSameWidth = 1e-9;  // m: a move this much under the held width still releases

absl::Status CheckWidthSpeed(const char* what, double width, double speed) {
  if (!std::isfinite(width) || width < 0 || width > panda::kMaxOpening) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": width must be in [0, ", panda::kMaxOpening, "] m, got ", width));
  }
  if (!std::isfinite(speed) || speed <= 0 || speed > kMaxFingerSpeed) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": speed must be in (0, ", kMaxFingerSpeed, "] m/s, got ", speed));
  }
  return absl::OkStatus();
}

Pose Translated(const Pose& X, const Vec3& d) {
  Pose out = X;
  out.translation() += d;
  return out;
}

}  // namespace

double Workcell::MoveFinger(bool left, double from, double to, int* touched) const {
  *touched = -1;
  const auto X_WL = LinkPosesAt(q_, 0.0, 0.0);
  const int l = static_cast<int>(left ? panda::Link::kLeftFinger : panda::Link::kRightFinger);
  const Pose X_W0 = X_WL[l];  // the finger at zero travel
  const Vec3 out_W =
      (left ? 1.0 : -1.0) * X_WL[static_cast<int>(panda::Link::kHand)].linear().col(1);
  const internal::Body& finger = bodies_->link(l);
  const int steps = static_cast<int>(std::ceil(std::abs(to - from) / kFingerStep));
  double at = from;
  for (int s = 1; s <= steps; ++s) {
    const double next = s == steps ? to : from + (to - from) * (double(s) / steps);
    const Pose X_WF = Translated(X_W0, next * out_W);
    for (int i = 0; i < static_cast<int>(objects_.size()) && *touched < 0; ++i) {
      if (i == held_ || objects_[i].on_floor) continue;
      if (internal::Touches(finger, X_WF, *objects_[i].body, objects_[i].X_WO)) *touched = i;
    }
    if (*touched < 0 && internal::TouchesTable(finger, X_WF, table_)) *touched = -2;
    if (*touched != -1) return at;  // stop one step short: touching, not penetrating
    at = next;
  }
  return at;
}

absl::StatusOr<GripperResult> Workcell::GripperMove(double width, double speed) {
  const auto t0 = std::chrono::steady_clock::now();
  if (absl::Status s = CheckWidthSpeed("GripperMove", width, speed); !s.ok()) return s;
  if (motion_) return absl::FailedPreconditionError("GripperMove: the arm is moving");
  GripperResult r;
  const double before = finger_left_ + finger_right_;
  if (held_ >= 0 && width >= before - kSameWidth) {
    // A move to the held width or wider releases: a move is position
    // control, it ends the grasp's squeeze (as libfranka's move after a
    // grasp), so the object falls. An object held at the full opening
    // could otherwise never be let go.
    finger_left_ = finger_right_ = 0.5 * width;
    r.release = Release();
    r.reason = "released";
  } else if (held_ >= 0) {
    r.held = true;  // squeezing a held object: the fingers stay on it
    r.object = held_;
    r.reason = "holding";
  } else {
    int tl = -1, tr = -1;
    finger_left_ = MoveFinger(true, finger_left_, 0.5 * width, &tl);
    finger_right_ = MoveFinger(false, finger_right_, 0.5 * width, &tr);
    r.left_contact = tl != -1;
    r.right_contact = tr != -1;
    r.left_object = tl;
    r.right_object = tr;
    r.reason = (r.left_contact || r.right_contact) ? "stopped at contact" : "reached";
  }
  r.width = finger_left_ + finger_right_;
  r.duration_s = std::abs(r.width - before) / speed;
  time_s_ += r.duration_s;
  ++sequence_;
  AddComputeTime(t0);
  return r;
}

absl::StatusOr<GripperResult> Workcell::GripperGrasp(double width, double speed, double force,
                                                     double epsilon_inner, double epsilon_outer) {
  const auto t0 = std::chrono::steady_clock::now();
  if (absl::Status s = CheckWidthSpeed("GripperGrasp", width, speed); !s.ok()) return s;
  if (!std::isfinite(force) || force < 0 || force > kMaxGraspForce) {
    return absl::InvalidArgumentError(
        absl::StrCat("GripperGrasp: force must be in [0, ", kMaxGraspForce, "] N, got ", force));
  }
  if (!std::isfinite(epsilon_inner) || !std::isfinite(epsilon_outer) || epsilon_inner < 0 ||
      epsilon_outer < 0) {
    return absl::InvalidArgumentError("GripperGrasp: tolerances must be finite and >= 0");
  }
  if (motion_) return absl::FailedPreconditionError("GripperGrasp: the arm is moving");
  if (held_ >= 0) return absl::FailedPreconditionError("GripperGrasp: already holding an object");
  const double before = finger_left_ + finger_right_;
  if (before < width - epsilon_inner) {
    return absl::FailedPreconditionError(
        absl::StrCat("GripperGrasp: the fingers (", before,
                     " m) are narrower than the grasp width; open them first"));
  }
  ++metrics_.grasps_attempted;
  GripperResult r;
  int tl = -1, tr = -1;
  finger_left_ = MoveFinger(true, finger_left_, 0.0, &tl);
  finger_right_ = MoveFinger(false, finger_right_, 0.0, &tr);
  r.width = finger_left_ + finger_right_;
  r.left_contact = tl != -1;
  r.right_contact = tr != -1;
  r.left_object = tl;
  r.right_object = tr;
  r.duration_s = (before - r.width) / speed;
  time_s_ += r.duration_s;
  ++sequence_;

  if (tl < 0 || tr < 0 || tl != tr) {
    r.reason = !r.left_contact && !r.right_contact ? "closed on nothing"
               : (tl == -2 || tr == -2)            ? "a finger touched the table"
               : tl != tr && tl >= 0 && tr >= 0    ? "the fingers touched different objects"
                                                   : "only one finger touched an object";
  } else if (r.width < width - epsilon_inner || r.width > width + epsilon_outer) {
    r.reason = absl::StrCat("width ", r.width, " m outside [", width - epsilon_inner, ", ",
                            width + epsilon_outer, "]");
  } else {
    // Antipodal test: the parallel-jaw pads squeeze along the closing axis,
    // which must lie inside the friction cone (half-angle atan(mu)) about
    // the inward normal of a face each finger presses. The faces a finger
    // presses are those it crosses one step further in: a flat pad over an
    // object's edge presses the face beside it, and the face across the
    // edge, touched only along it, carries no squeeze. FCL's one nearest
    // triangle is an arbitrary pick among such ties: a cube held square
    // with its top edge within the pads read as 90 degrees off
    // (GraspTest.AFlatPadOverAnEdgeHoldsByTheFaceItPresses).
    const auto X_WL = LinkPoses();
    const SimObject& obj = objects_[tl];
    // From the left finger toward the right one: the hand's -y axis.
    const Vec3 d = -X_WL[static_cast<int>(panda::Link::kHand)].linear().col(1);
    const auto X_WL_in = LinkPosesAt(q_, std::max(0.0, finger_left_ - kFingerStep),
                                     std::max(0.0, finger_right_ - kFingerStep));
    struct FingerContact {
      double cos_axis;  // cosine between the squeeze and the best pressed face's inward normal
      Vec3 p_W;         // the nearest point on the object
    };
    auto contact = [&](panda::Link link, const Vec3& squeeze_W) {
      const int l = static_cast<int>(link);
      const internal::Nearest near =
          internal::NearestPoints(bodies_->link(l), X_WL[l], *obj.body, obj.X_WO);
      std::vector<int> faces =
          internal::CrossingTrianglesOfB(bodies_->link(l), X_WL_in[l], *obj.body, obj.X_WO, 256);
      if (faces.empty()) faces.push_back(near.triangle_b);
      FingerContact c{-1.0, near.p_b_W};
      for (int f : faces)
        c.cos_axis =
            std::max(c.cos_axis, (-internal::FaceNormal_W(*obj.body, obj.X_WO, f)).dot(squeeze_W));
      return c;
    };
    const FingerContact left = contact(panda::Link::kLeftFinger, d);
    const FingerContact right = contact(panda::Link::kRightFinger, -d);
    const double cos_cone = std::cos(std::atan(options_.friction_mu));
    const bool left_ok = left.cos_axis >= cos_cone;
    const bool right_ok = right.cos_axis >= cos_cone;
    if (!left_ok || !right_ok) {
      auto deg = [](double c) { return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI; };
      r.reason = absl::StrFormat(
          "contacts not antipodal within the friction cone (%.1f deg): left %.1f deg at "
          "(%.3f, %.3f, %.3f), right %.1f deg at (%.3f, %.3f, %.3f)",
          deg(cos_cone), deg(left.cos_axis), left.p_W.x(), left.p_W.y(), left.p_W.z(),
          deg(right.cos_axis), right.p_W.x(), right.p_W.y(), right.p_W.z());
    } else {
      held_ = tl;
      X_HO_ = X_WL[static_cast<int>(panda::Link::kHand)].inverse() * obj.X_WO;
      r.held = true;
      r.object = tl;
      r.reason = "held";
      ++metrics_.grasps_succeeded;
      RefreshReach();
    }
  }
  AddComputeTime(t0);
  return r;
}

bool Workcell::CollidesWithWorld(int id, const Pose& X_WO) const {
  const internal::Body& body = *objects_[id].body;
  if (internal::TouchesTable(body, X_WO, table_)) return true;
  for (int i = 0; i < static_cast<int>(objects_.size()); ++i) {
    if (i == id || i == held_ || objects_[i].on_floor) continue;
    if (internal::Touches(body, X_WO, *objects_[i].body, objects_[i].X_WO)) return true;
  }
  return false;
}

Pose Workcell::DropToRest(int id, const Pose& X_WO, bool* resting) const {
  *resting = true;
  if (CollidesWithWorld(id, X_WO)) return X_WO;  // let go inside something: it stays
  const Vec3 extent = objects_[id].model->bounds_O.extent();
  const double step = std::clamp(0.5 * extent.minCoeff(), kRestResolution, 0.005);
  const double floor_z = -table_.thickness - 0.05;
  double free = 0, hit = -1;
  for (int s = 1; s < 100000; ++s) {
    const double d = s * step;
    const Pose X = Translated(X_WO, Vec3(0, 0, -d));
    if (CollidesWithWorld(id, X)) {
      hit = d;
      break;
    }
    if (TransformBounds(X, objects_[id].model->bounds_O).max.z() < floor_z) {
      *resting = false;  // below the table top: it missed the table
      return X;
    }
    free = d;
  }
  while (hit - free > kRestResolution) {
    const double mid = 0.5 * (free + hit);
    (CollidesWithWorld(id, Translated(X_WO, Vec3(0, 0, -mid))) ? hit : free) = mid;
  }
  return Translated(X_WO, Vec3(0, 0, -free));
}

bool Workcell::Stable(int id, const Pose& X_WO) const {
  const SimObject& obj = objects_[id];
  const auto& V = obj.model->mesh_O.vertices;
  Aabb table_box;
  table_box.min = Vec3(table_.center_x - 0.5 * table_.size_x, table_.center_y - 0.5 * table_.size_y,
                       -table_.thickness);
  table_box.max =
      Vec3(table_.center_x + 0.5 * table_.size_x, table_.center_y + 0.5 * table_.size_y, 0);
  const Aabb bounds_W = TransformBounds(X_WO, obj.model->bounds_O);
  std::vector<Eigen::Vector2d> support, on_table;
  // Its own vertices just above the table plane or another object...
  for (int64_t v = 0; v < V.rows(); ++v) {
    const Vec3 p = X_WO * Vec3(V.row(v).transpose());
    const Vec3 q = p - Vec3(0, 0, kSupportTolerance);
    if (table_.present && q.z() <= 0 && p.z() >= -kSupportTolerance)
      on_table.emplace_back(p.x(), p.y());
    bool supported = false;
    for (int j = 0; j < static_cast<int>(objects_.size()) && !supported; ++j) {
      if (j == id || j == held_ || objects_[j].on_floor) continue;
      const Aabb b = TransformBounds(objects_[j].X_WO, objects_[j].model->bounds_O);
      if (!b.Contains(q)) continue;
      const Vec3 q_O = objects_[j].X_WO.inverse() * q;
      supported = objects_[j].body->mesh->WindingNumber(q_O) > 0.5;
    }
    if (supported) support.emplace_back(p.x(), p.y());
  }
  // The contact with the table is the object's footprint on the table
  // plane clipped to the table top (an object over an edge rests on part).
  if (table_.present && !on_table.empty()) {
    std::vector<Eigen::Vector2d> poly = ConvexHull2d(on_table);
    if (poly.size() < 3) poly = on_table;
    poly = ClipToBox(poly, Eigen::Vector2d(table_box.min.x(), table_box.min.y()),
                     Eigen::Vector2d(table_box.max.x(), table_box.max.y()));
    support.insert(support.end(), poly.begin(), poly.end());
  }
  // ...and supporting objects' vertices just below it.
  for (int j = 0; j < static_cast<int>(objects_.size()); ++j) {
    if (j == id || j == held_ || objects_[j].on_floor) continue;
    const auto& U = objects_[j].model->mesh_O.vertices;
    for (int64_t u = 0; u < U.rows(); ++u) {
      const Vec3 p = objects_[j].X_WO * Vec3(U.row(u).transpose());
      const Vec3 q = p + Vec3(0, 0, kSupportTolerance);
      if (!bounds_W.Contains(q)) continue;
      if (obj.body->mesh->WindingNumber(X_WO.inverse() * q) > 0.5)
        support.emplace_back(p.x(), p.y());
    }
  }
  // Statically stable: the centre of mass (the origin of O) projects inside
  // the convex hull of the support points.
  const Vec3 com = X_WO.translation();
  return InsideConvex(ConvexHull2d(support), Eigen::Vector2d(com.x(), com.y()));
}

ReleaseResult Workcell::Release() {
  ReleaseResult r;
  if (held_ < 0) return r;
  const int id = held_;
  const Pose X_release = HeldPose_W(LinkPoses());
  held_ = -1;
  RefreshReach();
  SimObject& obj = objects_[id];
  obj.X_WO = X_release;
  r.released = true;
  r.object = id;
  ++metrics_.placements_attempted;
  r.collision_free_release = !CollidesWithWorld(id, X_release);
  bool resting = false;
  Pose X_rest = DropToRest(id, X_release, &resting);
  r.resting = resting;
  r.stable = resting && Stable(id, X_rest);
  const Vec3 com = X_rest.translation();
  const bool over_table = table_.present &&
                          std::abs(com.x() - table_.center_x) <= 0.5 * table_.size_x &&
                          std::abs(com.y() - table_.center_y) <= 0.5 * table_.size_y;
  if (resting && !r.stable) {
    r.toppled = true;
    ++metrics_.toppled;
    if (over_table) {
      // Left in the stable pose nearest its orientation, centre of mass
      // where it was, dropped again from above everything.
      const Mat3 R_WO = X_rest.linear();
      const Vec3 down_O = R_WO.transpose() * Vec3(0, 0, -1);
      const auto& poses = obj.model->stable_poses;
      size_t best = 0;
      double best_dot = -2;
      for (size_t k = 0; k < poses.size(); ++k) {
        const double dot = (poses[k].X_TO.linear().transpose() * Vec3(0, 0, -1)).dot(down_O);
        if (dot > best_dot) best_dot = dot, best = k;
      }
      const Pose& X_TO = poses[best].X_TO;
      const Mat3 M = R_WO * X_TO.linear().transpose();
      double top = 0;
      for (const SimObject& o : objects_)
        if (!o.on_floor) top = std::max(top, TransformBounds(o.X_WO, o.model->bounds_O).max.z());
      Pose X_WT = Pose::Identity();
      X_WT.linear() = AxisAngle(Vec3::UnitZ(), std::atan2(M(1, 0), M(0, 0)));
      X_WT.translation() = Vec3(com.x(), com.y(), top + 0.01);
      obj.X_WO = X_WT;  // placeholder while it cannot collide with itself
      X_rest = DropToRest(id, X_WT * X_TO, &resting);
    } else {
      resting = false;  // its centre of mass is past the edge: over it goes
    }
  }
  if (!resting) {
    r.fell_off_table = true;
    obj.on_floor = true;
    ++metrics_.drops;
  }
  obj.X_WO = X_rest;
  r.X_WO = X_rest;
  r.fall_height = std::max(0.0, X_release.translation().z() - X_rest.translation().z());
  r.in_zone = !obj.on_floor && InZone(X_rest.translation());
  // Each object counts once: one picked again from where it was put and
  // put down again is one object rearranged, not two.
  if (r.in_zone && r.stable && !obj.placed_in_zone) {
    obj.placed_in_zone = true;
    ++metrics_.placements_in_zone;
  }
  if (r.placement_succeeded() && !obj.placed) {
    obj.placed = true;
    ++metrics_.placements_succeeded;
  }
  return r;
}

}  // namespace scn::sim
