// Conversions between scn.robot.v1 messages and the simulator's types, at
// the driver's edge and nowhere else.
#pragma once

#include "absl/status/status.h"
#include "core/sim/workcell.h"
#include "scn/robot/v1/robot_driver.pb.h"

namespace scn::sim_driver {

namespace pb = ::scn::robot::v1;

void ToProto(const Pose& X, pb::Pose* out);
void ToProto(const sim::RobotState& s, pb::JointState* out);
void ToProto(const sim::Contact& c, pb::Contact* out);
void ToProto(const sim::ReleaseResult& r, pb::ReleaseOutcome* out);
void ToProto(const sim::GripperResult& r, pb::GripperResponse* out);
void ToProto(const sim::EpisodeMetrics& m, pb::EpisodeMetrics* out);
pb::MotionStatus ToProto(sim::MotionStatus s);

// Waypoints from the request: InvalidArgument for a wrong joint count or a
// non-finite value (limits are checked by the workcell).
absl::Status FromProto(const pb::ExecuteTrajectoryRequest& request,
                       std::vector<sim::Waypoint>* waypoints);

}  // namespace scn::sim_driver
