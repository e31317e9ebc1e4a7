#include "sim_driver/convert.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace scn::sim_driver {

void ToProto(const Pose& X, pb::Pose* out) {
  out->clear_translation();
  out->clear_quaternion();
  for (int i = 0; i < 3; ++i) out->add_translation(X.translation()[i]);
  const Eigen::Quaterniond q(X.linear());
  out->add_quaternion(q.w());
  out->add_quaternion(q.x());
  out->add_quaternion(q.y());
  out->add_quaternion(q.z());
}

pb::MotionStatus ToProto(sim::MotionStatus s) {
  switch (s) {
    case sim::MotionStatus::kIdle:
      return pb::IDLE;
    case sim::MotionStatus::kMoving:
      return pb::MOVING;
    case sim::MotionStatus::kReached:
      return pb::REACHED;
    case sim::MotionStatus::kStopped:
      return pb::STOPPED;
    case sim::MotionStatus::kCollided:
      return pb::COLLIDED;
  }
  return pb::MOTION_STATUS_UNSPECIFIED;
}

void ToProto(const sim::RobotState& s, pb::JointState* out) {
  out->set_stamp_s(s.time_s);
  out->set_wall_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count());
  out->set_sequence(s.sequence);
  out->clear_q();
  out->clear_dq();
  for (int i = 0; i < panda::kNumJoints; ++i) {
    out->add_q(s.q[i]);
    out->add_dq(s.dq[i]);
  }
  out->set_finger_width(s.finger_width);
  out->set_motion_status(ToProto(s.status));
  out->set_waypoint_index(s.waypoint_index);
  out->set_gripper_is_grasped(s.held_object >= 0);
}

void ToProto(const sim::Contact& c, pb::Contact* out) {
  out->set_type(static_cast<pb::ContactType>(static_cast<int>(c.type) + 1));
  out->set_link(c.link);
  out->set_other_link(c.other_link);
  out->set_object_id(c.object);
  out->set_depth_m(c.depth);
  out->set_time_s(c.time_s);
}

void ToProto(const sim::ReleaseResult& r, pb::ReleaseOutcome* out) {
  out->set_released(r.released);
  out->set_object_id(r.object);
  out->set_resting(r.resting);
  out->set_stable(r.stable);
  out->set_toppled(r.toppled);
  out->set_fell_off_table(r.fell_off_table);
  out->set_in_zone(r.in_zone);
  out->set_placement_succeeded(r.placement_succeeded());
  out->set_fall_height_m(r.fall_height);
  ToProto(r.X_WO, out->mutable_x_wo());
}

void ToProto(const sim::GripperResult& r, pb::GripperResponse* out) {
  out->set_grasped(r.held);
  out->set_width(r.width);
  out->set_duration_s(r.duration_s);
  out->set_sim_left_contact(r.left_contact);
  out->set_sim_right_contact(r.right_contact);
  out->set_sim_reason(r.reason);
  if (r.release.released) ToProto(r.release, out->mutable_sim_release());
}

void ToProto(const sim::EpisodeMetrics& m, pb::EpisodeMetrics* out) {
  out->set_grasps_attempted(m.grasps_attempted);
  out->set_grasps_succeeded(m.grasps_succeeded);
  out->set_placements_attempted(m.placements_attempted);
  out->set_placements_succeeded(m.placements_succeeded);
  out->set_placements_in_zone(m.placements_in_zone);
  out->set_toppled(m.toppled);
  out->set_drops(m.drops);
  for (int t = 0; t < sim::kNumContactTypes; ++t) {
    auto* c = out->add_collisions_by_type();
    c->set_type(static_cast<pb::ContactType>(t + 1));
    c->set_count(m.collisions_by_type[t]);
    c->set_max_depth_m(m.max_depth_by_type[t]);
  }
  for (const sim::CollisionEvent& e : m.collisions) ToProto(e.contact, out->add_collisions());
  out->set_sim_time_s(m.sim_time_s);
  out->set_wall_time_s(m.wall_time_s);
  out->set_compute_time_s(m.compute_time_s);
  out->set_collision_checks(m.checks);
}

absl::Status FromProto(const pb::ExecuteTrajectoryRequest& request,
                       std::vector<sim::Waypoint>* waypoints) {
  waypoints->clear();
  for (int i = 0; i < request.waypoints_size(); ++i) {
    const pb::Waypoint& w = request.waypoints(i);
    if (w.q_size() != panda::kNumJoints) {
      return absl::InvalidArgumentError(
          absl::StrCat("waypoint ", i, " has ", w.q_size(), " joint values; the Panda has 7"));
    }
    sim::Waypoint out;
    for (int j = 0; j < panda::kNumJoints; ++j) {
      if (!std::isfinite(w.q(j))) {
        return absl::InvalidArgumentError(
            absl::StrCat("waypoint ", i, " joint ", j + 1, " is not finite"));
      }
      out.q[j] = w.q(j);
    }
    out.tolerance_rad = w.tolerance_rad() > 0 ? w.tolerance_rad() : 0.01;
    if (!std::isfinite(w.tolerance_rad()) || w.tolerance_rad() < 0) {
      return absl::InvalidArgumentError(absl::StrCat("waypoint ", i, " has a bad tolerance"));
    }
    out.precise = w.precise();
    waypoints->push_back(out);
  }
  return absl::OkStatus();
}

}  // namespace scn::sim_driver
