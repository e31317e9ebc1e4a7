// What the robot driver's clients (robot_driver_client.cc,
// sim_control_client.cc) share at the proto edge: the channel, status and
// message conversions. Internal: included by those .cc files only, so that
// no public header carries proto or gRPC types.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/client_context.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/robot_driver.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"

namespace scn::client::internal {

// A channel to a robot driver at `target`, connected within
// connect_timeout (UNAVAILABLE naming `client` otherwise).
absl::StatusOr<std::shared_ptr<grpc::Channel>> ConnectDriverChannel(
    const std::string& client, const std::string& target,
    std::chrono::milliseconds connect_timeout);

// The driver's status with the call named: "call: message".
absl::Status FromGrpc(const grpc::Status& s, const char* call);

// One unary call, fn(&context, req, resp), with `deadline` from now.
template <typename Req, typename Resp, typename Fn>
absl::Status UnaryCall(const char* call, std::chrono::milliseconds deadline, const Req& req,
                       Resp* resp, Fn fn) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + deadline);
  return FromGrpc(fn(&ctx, req, resp), call);
}

Pose FromProto(const ::scn::robot::v1::Pose& p);
RobotMotionStatus FromProto(::scn::robot::v1::MotionStatus s);
RobotJointState FromProto(const ::scn::robot::v1::JointState& s);
SimContact FromProto(const ::scn::robot::v1::Contact& c);
// Joints 1..7 (missing ones zero).
panda::JointVector Joints(const google::protobuf::RepeatedField<double>& v);

}  // namespace scn::client::internal
