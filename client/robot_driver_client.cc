#include "client/robot_driver_client.h"

#include <grpcpp/grpcpp.h>

#include <cstring>

#include "absl/strings/str_cat.h"
#include "scn/health/v1/health.grpc.pb.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"

namespace scn::client {
namespace {

namespace pb = ::scn::robot::v1;
namespace health = ::grpc::health::v1;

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
  std::unique_ptr<pb::SimControl::Stub> control;
  std::unique_ptr<health::Health::Stub> health;

  void Deadline(grpc::ClientContext* ctx, std::chrono::milliseconds d) const {
    ctx->set_deadline(std::chrono::system_clock::now() + d);
  }
  // One unary call with the options' deadline.
  template <typename Req, typename Resp, typename Fn>
  absl::Status Call(const char* name, const Req& req, Resp* resp, Fn fn) const {
    grpc::ClientContext ctx;
    Deadline(&ctx, options.deadline);
    return FromGrpc(fn(&ctx, req, resp), name);
  }
};

RobotDriverClient::RobotDriverClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotDriverClient::~RobotDriverClient() = default;

absl::StatusOr<std::unique_ptr<RobotDriverClient>> RobotDriverClient::Connect(
    const RobotDriverClientOptions& options) {
  if (options.target.empty()) return absl::InvalidArgumentError("RobotDriverClient: empty target");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_MAX_RECEIVE_MESSAGE_LENGTH, 64 << 20);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt("grpc.initial_reconnect_backoff_ms", 100);
  impl->channel =
      grpc::CreateCustomChannel(options.target, grpc::InsecureChannelCredentials(), args);
  if (!impl->channel->WaitForConnected(std::chrono::system_clock::now() +
                                       options.connect_timeout)) {
    return absl::UnavailableError(
        absl::StrCat("RobotDriverClient: cannot reach the driver at ", options.target));
  }
  impl->driver = pb::RobotDriver::NewStub(impl->channel);
  impl->control = pb::SimControl::NewStub(impl->channel);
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

absl::StatusOr<GripperOutcome> RobotDriverClient::GripperGrasp(double width, double speed,
                                                               double force, double epsilon_inner,
                                                               double epsilon_outer) {
  pb::GripperGraspRequest req;
  req.set_width(width);
  req.set_speed(speed);
  req.set_force(force);
  req.set_epsilon_inner(epsilon_inner);
  req.set_epsilon_outer(epsilon_outer);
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

absl::StatusOr<DepthFrame> RobotDriverClient::CaptureDepth(bool sim_noise, uint64_t noise_seed,
                                                           bool sim_segments,
                                                           const std::string& camera) {
  pb::CaptureDepthRequest req;
  req.set_camera(camera);
  req.set_noise(sim_noise);
  req.set_noise_seed(noise_seed);
  req.set_sim_segments(sim_segments);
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
  for (const auto& l : r.sim_labels()) out.sim_label_kinds.push_back(l.kind());
  out.state = FromProto(r.state());
  out.X_BC = FromProto(r.x_bc());
  return out;
}

absl::StatusOr<int> RobotDriverClient::SimReset(const SimSceneRequest& request) {
  pb::ResetRequest req;
  req.set_scene(request.scene);
  req.set_seed(request.seed);
  req.set_num_objects(request.num_objects);
  for (const std::string& c : request.categories) req.add_categories(c);
  req.set_max_object_width(request.max_object_width);
  pb::ResetResponse r;
  absl::Status s = impl_->Call(
      "Reset", req, &r, [&](auto* c, auto& q, auto* p) { return impl_->control->Reset(c, q, p); });
  if (!s.ok()) return s;
  return r.num_objects();
}

absl::Status RobotDriverClient::SimSetPlacementZone(double min_x, double min_y, double max_x,
                                                    double max_y) {
  pb::SetPlacementZoneRequest req;
  req.set_min_x(min_x);
  req.set_min_y(min_y);
  req.set_max_x(max_x);
  req.set_max_y(max_y);
  pb::SetPlacementZoneResponse r;
  return impl_->Call("SetPlacementZone", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->control->SetPlacementZone(c, q, p);
  });
}

absl::StatusOr<SimMetrics> RobotDriverClient::SimGetMetrics() {
  pb::EpisodeMetrics r;
  absl::Status s = impl_->Call(
      "GetEpisodeMetrics", pb::GetEpisodeMetricsRequest(), &r,
      [&](auto* c, auto& q, auto* p) { return impl_->control->GetEpisodeMetrics(c, q, p); });
  if (!s.ok()) return s;
  SimMetrics out;
  out.grasps_attempted = r.grasps_attempted();
  out.grasps_succeeded = r.grasps_succeeded();
  out.placements_attempted = r.placements_attempted();
  out.placements_succeeded = r.placements_succeeded();
  out.placements_in_zone = r.placements_in_zone();
  out.toppled = r.toppled();
  out.drops = r.drops();
  for (const auto& c : r.collisions()) out.collisions.push_back(FromProto(c));
  for (const auto& c : r.collisions_by_type())
    out.collisions_by_type.emplace_back(pb::ContactType_Name(c.type()), c.count());
  out.sim_time_s = r.sim_time_s();
  out.wall_time_s = r.wall_time_s();
  out.compute_time_s = r.compute_time_s();
  out.collision_checks = r.collision_checks();
  return out;
}

absl::StatusOr<std::vector<SimObjectTruth>> RobotDriverClient::SimGetGroundTruth() {
  pb::GroundTruth r;
  absl::Status s = impl_->Call(
      "GetGroundTruth", pb::GetGroundTruthRequest(), &r,
      [&](auto* c, auto& q, auto* p) { return impl_->control->GetGroundTruth(c, q, p); });
  if (!s.ok()) return s;
  std::vector<SimObjectTruth> out;
  for (const auto& o : r.objects()) {
    SimObjectTruth t;
    t.id = o.id();
    t.name = o.name();
    t.category = o.category();
    t.X_WO = FromProto(o.x_wo());
    for (int i = 0; i < 3 && o.bounds_min_o_size() == 3 && o.bounds_max_o_size() == 3; ++i) {
      t.bounds_O.min[i] = o.bounds_min_o(i);
      t.bounds_O.max[i] = o.bounds_max_o(i);
    }
    t.held = o.held();
    t.on_floor = o.on_floor();
    out.push_back(t);
  }
  return out;
}

absl::StatusOr<std::string> RobotDriverClient::SimRenderPicture(int width, int height) {
  pb::RenderPictureRequest req;
  req.set_width(width);
  req.set_height(height);
  pb::Picture r;
  absl::Status s = impl_->Call("RenderPicture", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->control->RenderPicture(c, q, p);
  });
  if (!s.ok()) return s;
  return r.png();
}

}  // namespace scn::client
