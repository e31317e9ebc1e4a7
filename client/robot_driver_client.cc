#include "client/robot_driver_client.h"

#include <grpcpp/grpcpp.h>

#include <cstring>

#include "absl/strings/str_cat.h"
#include "client/robot_proto.h"
#include "scn/health/v1/health.grpc.pb.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"

namespace scn::client {
namespace {

namespace pb = ::scn::robot::v1;
namespace health = ::grpc::health::v1;
using internal::FromGrpc;
using internal::FromProto;
using internal::Joints;

GripperOutcome FromProto(const pb::GripperResponse& r) {
  GripperOutcome out;
  out.grasped = r.grasped();
  out.width = r.width();
  out.duration_s = r.duration_s();
  out.sim_reason = r.sim_reason();
  out.released = r.sim_release().released();
  out.placement_succeeded = r.sim_release().placement_succeeded();
  out.toppled = r.sim_release().toppled();
  out.fell_off_table = r.sim_release().fell_off_table();
  return out;
}

}  // namespace

struct RobotDriverClient::Impl {
  RobotDriverClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<pb::RobotDriver::Stub> driver;
  std::unique_ptr<health::Health::Stub> health;

  void Deadline(grpc::ClientContext* ctx, std::chrono::milliseconds d) const {
    ctx->set_deadline(std::chrono::system_clock::now() + d);
  }
  // One unary call with the options' deadline.
  template <typename Req, typename Resp, typename Fn>
  absl::Status Call(const char* name, const Req& req, Resp* resp, Fn fn) const {
    return internal::UnaryCall(name, options.deadline, req, resp, fn);
  }
};

RobotDriverClient::RobotDriverClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotDriverClient::~RobotDriverClient() = default;

absl::StatusOr<std::unique_ptr<RobotDriverClient>> RobotDriverClient::Connect(
    const RobotDriverClientOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      internal::ConnectDriverChannel("RobotDriverClient", options.target, options.connect_timeout);
  if (!channel.ok()) return channel.status();
  impl->channel = std::move(*channel);
  impl->driver = pb::RobotDriver::NewStub(impl->channel);
  impl->health = health::Health::NewStub(impl->channel);
  return std::unique_ptr<RobotDriverClient>(new RobotDriverClient(std::move(impl)));
}

absl::Status RobotDriverClient::CheckHealth() {
  health::HealthCheckRequest req;
  req.set_service("scn.robot.v1.RobotDriver");
  health::HealthCheckResponse resp;
  absl::Status s = impl_->Call("Health.Check", req, &resp, [&](auto* ctx, auto& rq, auto* rs) {
    return impl_->health->Check(ctx, rq, rs);
  });
  if (!s.ok()) return s;
  if (resp.status() != health::HealthCheckResponse::SERVING)
    return absl::UnavailableError("the driver is not serving");
  return absl::OkStatus();
}

absl::StatusOr<RobotInfo> RobotDriverClient::GetRobotInfo() {
  pb::RobotInfo r;
  absl::Status s =
      impl_->Call("GetRobotInfo", pb::GetRobotInfoRequest(), &r,
                  [&](auto* c, auto& q, auto* p) { return impl_->driver->GetRobotInfo(c, q, p); });
  if (!s.ok()) return s;
  RobotInfo out;
  out.arm_model = r.arm_model();
  out.dof = r.dof();
  out.joint_names.assign(r.joint_names().begin(), r.joint_names().end());
  out.link_names.assign(r.link_names().begin(), r.link_names().end());
  out.lower = Joints(r.joint_lower_limits());
  out.upper = Joints(r.joint_upper_limits());
  out.velocity_limits = Joints(r.joint_velocity_limits());
  out.X_FT = FromProto(r.x_ft());
  out.X_WB = FromProto(r.x_wb());
  out.control_rate_hz = r.control_rate_hz();
  out.gripper_max_width = r.gripper_max_width();
  out.gripper_max_speed = r.gripper_max_speed();
  out.gripper_max_force = r.gripper_max_force();
  out.simulated = r.simulated();
  out.robot_geometry = r.robot_geometry();
  return out;
}

absl::StatusOr<RobotJointState> RobotDriverClient::GetJointState() {
  pb::JointState r;
  absl::Status s =
      impl_->Call("GetJointState", pb::GetJointStateRequest(), &r,
                  [&](auto* c, auto& q, auto* p) { return impl_->driver->GetJointState(c, q, p); });
  if (!s.ok()) return s;
  return FromProto(r);
}

absl::Status RobotDriverClient::StreamJointState(
    double rate_hz, std::chrono::milliseconds duration,
    const std::function<bool(const RobotJointState&)>& on_state) {
  grpc::ClientContext ctx;
  impl_->Deadline(&ctx, duration);
  pb::StreamJointStateRequest req;
  req.set_rate_hz(rate_hz);
  auto reader = impl_->driver->StreamJointState(&ctx, req);
  pb::JointState msg;
  while (reader->Read(&msg)) {
    if (!on_state(FromProto(msg))) {
      ctx.TryCancel();
      break;
    }
  }
  const grpc::Status st = reader->Finish();
  // Ending the stream ourselves (cancel or the duration) is not an error.
  if (st.error_code() == grpc::StatusCode::CANCELLED ||
      st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED)
    return absl::OkStatus();
  return FromGrpc(st, "StreamJointState");
}

absl::StatusOr<TrajectoryResult> RobotDriverClient::ExecuteTrajectory(
    const std::vector<RobotWaypoint>& waypoints, double velocity_scale,
    const std::function<void(const RobotJointState&)>& on_progress) {
  pb::ExecuteTrajectoryRequest req;
  for (const RobotWaypoint& w : waypoints) {
    auto* p = req.add_waypoints();
    for (int j = 0; j < panda::kNumJoints; ++j) p->add_q(w.q[j]);
    p->set_tolerance_rad(w.tolerance_rad);
    p->set_precise(w.precise);
  }
  req.set_velocity_scale(velocity_scale);
  grpc::ClientContext ctx;
  impl_->Deadline(&ctx, impl_->options.motion_deadline);
  auto reader = impl_->driver->ExecuteTrajectory(&ctx, req);
  TrajectoryResult out;
  pb::TrajectoryProgress msg;
  while (reader->Read(&msg)) {
    ++out.progress_messages;
    out.status = FromProto(msg.status());
    out.waypoint_index = msg.waypoint_index();
    out.final_state = FromProto(msg.state());
    for (const pb::Contact& c : msg.new_contacts()) out.contacts.push_back(FromProto(c));
    if (on_progress) on_progress(out.final_state);
  }
  if (absl::Status s = FromGrpc(reader->Finish(), "ExecuteTrajectory"); !s.ok()) return s;
  return out;
}

absl::StatusOr<RobotJointState> RobotDriverClient::Stop() {
  pb::StopResponse r;
  absl::Status s = impl_->Call("Stop", pb::StopRequest(), &r, [&](auto* c, auto& q, auto* p) {
    return impl_->driver->Stop(c, q, p);
  });
  if (!s.ok()) return s;
  return FromProto(r.state());
}

absl::StatusOr<GripperOutcome> RobotDriverClient::GripperMove(double width, double speed) {
  pb::GripperMoveRequest req;
  req.set_width(width);
  req.set_speed(speed);
  pb::GripperResponse r;
  absl::Status s = impl_->Call("GripperMove", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->driver->GripperMove(c, q, p);
  });
  if (!s.ok()) return s;
  return FromProto(r);
}

absl::StatusOr<GripperOutcome> RobotDriverClient::GripperGrasp(const GripperGraspRequest& request) {
  pb::GripperGraspRequest req;
  req.set_width(request.width);
  req.set_speed(request.speed);
  req.set_force(request.force);
  req.set_epsilon_inner(request.epsilon_inner);
  req.set_epsilon_outer(request.epsilon_outer);
  pb::GripperResponse r;
  absl::Status s = impl_->Call("GripperGrasp", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->driver->GripperGrasp(c, q, p);
  });
  if (!s.ok()) return s;
  return FromProto(r);
}

absl::StatusOr<RobotCameraInfo> RobotDriverClient::GetCameraInfo(const std::string& camera) {
  pb::GetCameraInfoRequest req;
  req.set_camera(camera);
  pb::CameraInfo r;
  absl::Status s = impl_->Call("GetCameraInfo", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->driver->GetCameraInfo(c, q, p);
  });
  if (!s.ok()) return s;
  RobotCameraInfo out;
  out.intrinsics.width = r.width();
  out.intrinsics.height = r.height();
  out.intrinsics.fx = r.fx();
  out.intrinsics.fy = r.fy();
  out.intrinsics.cx = r.cx();
  out.intrinsics.cy = r.cy();
  out.depth_encoding = r.depth_encoding();
  out.depth_scale = r.depth_scale();
  out.X_BC = FromProto(r.x_bc());
  out.X_WC = FromProto(r.x_wc());
  out.attached_to = r.attached_to();
  out.X_HC = FromProto(r.x_hc());
  return out;
}

absl::StatusOr<DepthFrame> RobotDriverClient::CaptureDepth(const DepthCaptureRequest& request) {
  pb::CaptureDepthRequest req;
  req.set_camera(request.camera);
  req.set_noise(request.sim_noise);
  req.set_noise_seed(request.sim_noise_seed);
  req.set_sim_segments(request.sim_segments);
  pb::DepthFrame r;
  absl::Status s = impl_->Call("CaptureDepth", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->driver->CaptureDepth(c, q, p);
  });
  if (!s.ok()) return s;
  const size_t n = size_t(r.width()) * r.height();
  if (r.depth().size() != n * sizeof(float))
    return absl::DataLossError("CaptureDepth: depth bytes do not match the image size");
  DepthFrame out;
  out.image.width = r.width();
  out.image.height = r.height();
  out.image.depth.resize(n);
  std::memcpy(out.image.depth.data(), r.depth().data(), r.depth().size());
  if (r.sim_segments().size() == n * sizeof(int32_t)) {
    out.image.segment.resize(n);
    std::memcpy(out.image.segment.data(), r.sim_segments().data(), r.sim_segments().size());
  }
  for (const auto& l : r.sim_labels()) {
    out.sim_label_kinds.push_back(l.kind());
    out.sim_label_object_ids.push_back(l.object_id());
  }
  out.state = FromProto(r.state());
  out.X_BC = FromProto(r.x_bc());
  return out;
}

}  // namespace scn::client
