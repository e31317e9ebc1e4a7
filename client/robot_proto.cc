#include "client/robot_proto.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace scn::client::internal {

namespace pb = ::scn::robot::v1;

absl::StatusOr<std::shared_ptr<grpc::Channel>> ConnectDriverChannel(
    const std::string& client, const std::string& target,
    std::chrono::milliseconds connect_timeout) {
  if (target.empty()) return absl::InvalidArgumentError(absl::StrCat(client, ": empty target"));
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_MAX_RECEIVE_MESSAGE_LENGTH, 64 << 20);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt("grpc.initial_reconnect_backoff_ms", 100);
  std::shared_ptr<grpc::Channel> channel =
      grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
  if (!channel->WaitForConnected(std::chrono::system_clock::now() + connect_timeout)) {
    return absl::UnavailableError(absl::StrCat(client, ": cannot reach the driver at ", target));
  }
  return channel;
}

absl::Status FromGrpc(const grpc::Status& s, const char* call) {
  if (s.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()),
                      absl::StrCat(call, ": ", s.error_message()));
}

Pose FromProto(const pb::Pose& p) {
  Pose X = Pose::Identity();
  if (p.translation_size() == 3)
    X.translation() = Vec3(p.translation(0), p.translation(1), p.translation(2));
  if (p.quaternion_size() == 4) {
    X.linear() =
        Eigen::Quaterniond(p.quaternion(0), p.quaternion(1), p.quaternion(2), p.quaternion(3))
            .normalized()
            .toRotationMatrix();
  }
  return X;
}

RobotMotionStatus FromProto(pb::MotionStatus s) {
  switch (s) {
    case pb::IDLE:
      return RobotMotionStatus::kIdle;
    case pb::MOVING:
      return RobotMotionStatus::kMoving;
    case pb::REACHED:
      return RobotMotionStatus::kReached;
    case pb::STOPPED:
      return RobotMotionStatus::kStopped;
    case pb::COLLIDED:
      return RobotMotionStatus::kCollided;
    default:
      return RobotMotionStatus::kUnknown;
  }
}

panda::JointVector Joints(const google::protobuf::RepeatedField<double>& v) {
  panda::JointVector q = panda::JointVector::Zero();
  for (int i = 0; i < std::min<int>(v.size(), panda::kNumJoints); ++i) q[i] = v[i];
  return q;
}

RobotJointState FromProto(const pb::JointState& s) {
  RobotJointState out;
  out.stamp_s = s.stamp_s();
  out.wall_time_ns = s.wall_time_ns();
  out.sequence = s.sequence();
  out.q = Joints(s.q());
  out.dq = Joints(s.dq());
  out.finger_width = s.finger_width();
  out.status = FromProto(s.motion_status());
  out.waypoint_index = s.waypoint_index();
  out.gripper_is_grasped = s.gripper_is_grasped();
  return out;
}

SimContact FromProto(const pb::Contact& c) {
  return {pb::ContactType_Name(c.type()),
          c.link(),
          c.other_link(),
          c.object_id(),
          c.depth_m(),
          c.time_s()};
}

}  // namespace scn::client::internal
