#include "sim_driver/driver.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/robot/panda_model.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"
#include "sim_driver/convert.h"
#include "sim_driver/faults.h"
#include "sim_driver/grasp_hints.h"
#include "spdlog/spdlog.h"

namespace scn::sim_driver {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMaxGripperSpeed = 0.2;
constexpr double kMaxGripperForce = 140.0;

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}
grpc::Status Invalid(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

grpc::Status ParseCamera(const std::string& name, bool* wrist) {
  *wrist = name == "wrist";
  if (name.empty() || name == "external" || *wrist) return grpc::Status::OK;
  return Invalid("unknown camera \"" + name + "\" (external or wrist)");
}

// The objects' ground truth (GetGroundTruth's and each history snapshot's).
void ObjectsToProto(const sim::Workcell& wc,
                    google::protobuf::RepeatedPtrField<pb::ObjectTruth>* out) {
  for (const sim::ObjectState& o : wc.Objects()) {
    auto* t = out->Add();
    t->set_id(o.id);
    t->set_name(o.name);
    t->set_category(CategoryName(o.category));
    ToProto(o.X_WO, t->mutable_x_wo());
    for (int i = 0; i < 3; ++i) {
      t->add_bounds_min_o(o.bounds_O.min[i]);
      t->add_bounds_max_o(o.bounds_O.max[i]);
    }
    t->set_held(o.held);
    t->set_on_floor(o.on_floor);
  }
}

// The one workcell; every call holds the mutex while it touches it.
struct Shared {
  DriverConfig config;
  std::mutex mu;
  std::unique_ptr<sim::Workcell> workcell;
  // The world after each gripper command since the last Reset
  // (GroundTruth.history): objects move only at those.
  std::vector<pb::WorldSnapshot> history;

  // Appends the world as it is now; the caller holds `mu`. Every gripper
  // call is recorded, refused ones too, so the n-th snapshot is the world
  // after the caller's n-th gripper command.
  void RecordWorld(const char* command) {
    pb::WorldSnapshot& w = history.emplace_back();
    w.set_command(command);
    w.set_time_s(workcell->state().time_s);
    ObjectsToProto(*workcell, w.mutable_objects());
    w.set_held_id(-1);
    Pose X_HO = Pose::Identity();
    const Pose X_WH = workcell->LinkPoses()[static_cast<int>(panda::Link::kHand)];
    for (const sim::ObjectState& o : workcell->Objects()) {
      if (!o.held) continue;
      w.set_held_id(o.id);
      X_HO = X_WH.inverse() * o.X_WO;
    }
    ToProto(X_HO, w.mutable_x_ho());
  }
  std::atomic<bool> shutting_down{false};
  InjectedFault fault = InjectedFault::kNone;
  // Motions stopped because their commander went away (cancelled call,
  // failed keepalive, progress not read in time) since the last Reset.
  int watchdog_stops = 0;

  // The command watchdog's stop (libfranka stops on lost communication):
  // the arm halts where it is; the call ends with `code`.
  grpc::Status StopLostCommand(grpc::StatusCode code, const std::string& why) {
    std::lock_guard<std::mutex> lock(mu);
    workcell->Stop();
    ++watchdog_stops;
    spdlog::warn("ExecuteTrajectory: {}: the arm stopped at robot time {:.3f} s", why,
                 workcell->state().time_s);
    return grpc::Status(code, "ExecuteTrajectory: " + why + "; the arm stopped");
  }

  // Sleeps until `simulated_s` of robot time is due at the real-time factor.
  void Pace(Clock::time_point start, double simulated_s, grpc::ServerContext* ctx) const {
    if (config.real_time_factor <= 0) return;
    const auto due =
        start + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(simulated_s / config.real_time_factor));
    while (Clock::now() < due && !ctx->IsCancelled() && !shutting_down)
      std::this_thread::sleep_for(
          std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(5)));
  }
};

class RobotDriverImpl final : public pb::RobotDriver::Service {
 public:
  explicit RobotDriverImpl(Shared* shared) : s_(shared) {}

  grpc::Status GetRobotInfo(grpc::ServerContext*, const pb::GetRobotInfoRequest*,
                            pb::RobotInfo* out) override {
    std::lock_guard<std::mutex> lock(s_->mu);
    const sim::Workcell& wc = *s_->workcell;
    out->set_arm_model("franka_panda");
    out->set_dof(panda::kNumJoints);
    for (int j = 0; j < panda::kNumJoints; ++j) {
      out->add_joint_names(absl::StrCat("panda_joint", j + 1));
      out->add_joint_lower_limits(panda::kLowerLimits[j]);
      out->add_joint_upper_limits(panda::kUpperLimits[j]);
      out->add_joint_velocity_limits(panda::kVelocityLimits[j]);
    }
    for (int l = 0; l < panda::kNumLinks; ++l)
      out->add_link_names(panda::LinkName(static_cast<panda::Link>(l)));
    Pose X_FT = Pose::Identity();
    X_FT.linear() = AxisAngle(Vec3::UnitZ(), panda::kHandYaw);
    X_FT.translation() = Vec3(0, 0, panda::kTcpOffset);
    ToProto(X_FT, out->mutable_x_ft());
    ToProto(wc.X_WB(), out->mutable_x_wb());
    out->set_control_rate_hz(wc.options().control_rate_hz);
    out->set_gripper_max_width(panda::kMaxOpening);
    out->set_gripper_max_speed(kMaxGripperSpeed);
    out->set_gripper_max_force(kMaxGripperForce);
    out->set_simulated(true);
    out->set_robot_geometry(wc.robot_model().from_meshes() ? "meshes" : "built-in");
    return grpc::Status::OK;
  }

  grpc::Status GetJointState(grpc::ServerContext*, const pb::GetJointStateRequest*,
                             pb::JointState* out) override {
    std::lock_guard<std::mutex> lock(s_->mu);
    ToProto(s_->workcell->state(), out);
    InjectIntoJointState(s_->fault, out);
    return grpc::Status::OK;
  }

  grpc::Status StreamJointState(grpc::ServerContext* ctx, const pb::StreamJointStateRequest* req,
                                grpc::ServerWriter<pb::JointState>* writer) override {
    const double rate = req->rate_hz() == 0 ? 100.0 : req->rate_hz();
    if (!(rate > 0 && rate <= 1000))
      return Invalid("StreamJointState: rate_hz must be in (0, 1000]");
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
    auto next = Clock::now();
    while (!ctx->IsCancelled() && !s_->shutting_down) {
      pb::JointState msg;
      {
        std::lock_guard<std::mutex> lock(s_->mu);
        ToProto(s_->workcell->state(), &msg);
      }
      InjectIntoJointState(s_->fault, &msg);
      if (!writer->Write(msg)) break;
      next += period;
      std::this_thread::sleep_until(next);
    }
    return grpc::Status::OK;
  }

  grpc::Status ExecuteTrajectory(grpc::ServerContext* ctx, const pb::ExecuteTrajectoryRequest* req,
                                 grpc::ServerWriter<pb::TrajectoryProgress>* writer) override {
    std::vector<sim::Waypoint> waypoints;
    if (auto st = FromProto(*req, &waypoints); !st.ok()) return ToGrpc(st);
    const double scale = req->velocity_scale() == 0 ? 1.0 : req->velocity_scale();
    const double period = req->progress_period_s() == 0 ? 0.05 : req->progress_period_s();
    if (!(period > 0 && period <= 10))
      return Invalid("ExecuteTrajectory: progress_period_s must be in (0, 10]");
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      if (auto st = s_->workcell->StartTrajectory(waypoints, scale); !st.ok()) return ToGrpc(st);
    }
    spdlog::info("ExecuteTrajectory: {} waypoints, velocity scale {}", waypoints.size(), scale);
    const auto start = Clock::now();
    double simulated = 0;
    const auto command_timeout = std::chrono::milliseconds(s_->config.command_timeout_ms);
    while (true) {
      // The caller's process died, its connection dropped or stopped
      // answering keepalive pings (a hung planner), or its deadline passed.
      if (ctx->IsCancelled())
        return s_->StopLostCommand(grpc::StatusCode::CANCELLED, "the call went away");
      if (s_->shutting_down) {
        std::lock_guard<std::mutex> lock(s_->mu);
        s_->workcell->Stop();
        return grpc::Status(grpc::StatusCode::CANCELLED,
                            "ExecuteTrajectory: the driver shuts down; the arm stopped");
      }
      pb::TrajectoryProgress msg;
      {
        std::lock_guard<std::mutex> lock(s_->mu);
        const sim::MotionProgress p = s_->workcell->Advance(period);
        msg.set_status(ToProto(p.status));
        msg.set_waypoint_index(p.waypoint_index);
        msg.set_num_waypoints(static_cast<int>(waypoints.size()));
        for (const sim::Contact& c : p.new_contacts) ToProto(c, msg.add_new_contacts());
        sim::RobotState state = s_->workcell->state();
        state.waypoint_index = p.waypoint_index;
        ToProto(state, msg.mutable_state());
      }
      simulated += period;
      const bool done = msg.status() != pb::MOVING;
      // Write blocks while the caller does not read its progress (flow
      // control). The simulated arm moves only between writes, so a stop
      // after a write that took longer than the timeout is where a real
      // controller's watchdog would have stopped it.
      const auto write_start = Clock::now();
      const bool written = writer->Write(msg);
      if (!written && !done)
        return s_->StopLostCommand(grpc::StatusCode::CANCELLED, "the caller went away");
      if (done) return grpc::Status::OK;
      if (command_timeout.count() > 0 && Clock::now() - write_start > command_timeout) {
        return s_->StopLostCommand(
            grpc::StatusCode::ABORTED,
            absl::StrCat("command watchdog: progress not read for over ",
                         s_->config.command_timeout_ms, " ms"));
      }
      s_->Pace(start, simulated, ctx);
    }
  }

  grpc::Status Stop(grpc::ServerContext*, const pb::StopRequest*, pb::StopResponse* out) override {
    std::lock_guard<std::mutex> lock(s_->mu);
    s_->workcell->Stop();
    ToProto(s_->workcell->state(), out->mutable_state());
    return grpc::Status::OK;
  }

  grpc::Status GripperMove(grpc::ServerContext* ctx, const pb::GripperMoveRequest* req,
                           pb::GripperResponse* out) override {
    absl::StatusOr<sim::GripperResult> r;
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      r = s_->workcell->GripperMove(req->width(), req->speed());
      s_->RecordWorld("gripper-move");
    }
    if (!r.ok()) return ToGrpc(r.status());
    ToProto(*r, out);
    s_->Pace(Clock::now(), r->duration_s, ctx);
    return grpc::Status::OK;
  }

  grpc::Status GripperGrasp(grpc::ServerContext* ctx, const pb::GripperGraspRequest* req,
                            pb::GripperResponse* out) override {
    absl::StatusOr<sim::GripperResult> r;
    double t_s = 0;
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      r = s_->workcell->GripperGrasp(req->width(), req->speed(), req->force(), req->epsilon_inner(),
                                     req->epsilon_outer());
      t_s = s_->workcell->state().time_s;
      s_->RecordWorld("gripper-grasp");
    }
    if (!r.ok()) return ToGrpc(r.status());
    ToProto(*r, out);
    // The sim time and the objects touched let a benchmark tie contacts
    // (stamped in sim time, by object) to the grasp they came with.
    spdlog::info("GripperGrasp: width {:.4f} grasped {} ({}) [sim {:.2f} s, fingers on {} / {}]",
                 r->width, r->held, r->reason, t_s, r->left_object, r->right_object);
    s_->Pace(Clock::now(), r->duration_s, ctx);
    return grpc::Status::OK;
  }

  grpc::Status GetCameraInfo(grpc::ServerContext*, const pb::GetCameraInfoRequest* req,
                             pb::CameraInfo* out) override {
    bool wrist = false;
    if (auto st = ParseCamera(req->camera(), &wrist); !st.ok()) return st;
    std::lock_guard<std::mutex> lock(s_->mu);
    const Camera camera = wrist ? s_->workcell->WristCamera() : s_->workcell->camera();
    out->set_width(camera.intrinsics.width);
    out->set_height(camera.intrinsics.height);
    out->set_fx(camera.intrinsics.fx);
    out->set_fy(camera.intrinsics.fy);
    out->set_cx(camera.intrinsics.cx);
    out->set_cy(camera.intrinsics.cy);
    out->set_depth_encoding("32FC1");
    out->set_depth_scale(1.0);
    ToProto(s_->workcell->X_WB().inverse() * camera.X_WC, out->mutable_x_bc());
    ToProto(camera.X_WC, out->mutable_x_wc());
    out->set_frame_id(wrist ? "wrist_camera" : "depth_camera");
    out->set_attached_to(wrist ? "hand" : "world");
    if (wrist) ToProto(sim::Workcell::X_HC(), out->mutable_x_hc());
    return grpc::Status::OK;
  }

  grpc::Status CaptureDepth(grpc::ServerContext*, const pb::CaptureDepthRequest* req,
                            pb::DepthFrame* out) override {
    bool wrist = false;
    if (auto st = ParseCamera(req->camera(), &wrist); !st.ok()) return st;
    sim::DepthCapture cap;
    Pose X_WB;
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      cap = wrist ? s_->workcell->CaptureWristDepth(req->noise(), req->noise_seed())
                  : s_->workcell->CaptureDepth(req->noise(), req->noise_seed());
      X_WB = s_->workcell->X_WB();
    }
    ToProto(X_WB.inverse() * cap.camera.X_WC, out->mutable_x_bc());
    out->set_camera(wrist ? "wrist" : "external");
    out->set_width(cap.image.width);
    out->set_height(cap.image.height);
    out->set_depth(std::string(reinterpret_cast<const char*>(cap.image.depth.data()),
                               cap.image.depth.size() * sizeof(float)));
    ToProto(cap.state, out->mutable_state());
    if (req->sim_segments()) {
      out->set_sim_segments(std::string(reinterpret_cast<const char*>(cap.image.segment.data()),
                                        cap.image.segment.size() * sizeof(int32_t)));
      static const char* kKinds[] = {"table", "object", "robot"};
      for (const sim::SegmentLabel& l : cap.labels) {
        auto* label = out->add_sim_labels();
        label->set_kind(kKinds[l.kind]);
        label->set_object_id(l.object);
        label->set_link(l.link);
      }
    }
    InjectIntoDepth(s_->fault, out);
    return grpc::Status::OK;
  }

 private:
  Shared* s_;
};

class SimControlImpl final : public pb::SimControl::Service {
 public:
  explicit SimControlImpl(Shared* shared) : s_(shared) {}

  grpc::Status Reset(grpc::ServerContext*, const pb::ResetRequest* req,
                     pb::ResetResponse* out) override {
    sim::SceneSpec spec;
    spec.seed = req->seed();
    spec.num_objects = req->num_objects();
    spec.categories.assign(req->categories().begin(), req->categories().end());
    spec.max_footprint_width =
        req->max_object_width() > 0 ? req->max_object_width() : s_->config.max_object_width;
    const std::string& scene = req->scene();
    if (scene == "user") {
      if (s_->config.objects_dir.empty())
        return Invalid("Reset: scene \"user\" needs the driver started with --objects DIR");
      spec.objects_dir = s_->config.objects_dir;
    } else if (scene != "" && scene != "procedural" && scene != "empty") {
      return Invalid(
          absl::StrCat("Reset: unknown scene \"", scene, "\" (procedural, user or empty)"));
    }
    std::lock_guard<std::mutex> lock(s_->mu);
    sim::Workcell& wc = *s_->workcell;
    s_->watchdog_stops = 0;
    s_->history.clear();
    if (scene == "empty") {
      if (req->num_objects() < 0 || req->num_objects() > 30)
        return Invalid("Reset: num_objects must be in [0, 30]");
      // Validate as a procedural reset would, then drop the objects.
      if (auto st = wc.Reset(spec); !st.ok()) return ToGrpc(st);
      wc.ClearScene();
    } else if (auto st = wc.Reset(spec); !st.ok()) {
      return ToGrpc(st);
    }
    spdlog::info("Reset: scene '{}' seed {} -> {} objects", scene, spec.seed, wc.Objects().size());
    out->set_num_objects(static_cast<int>(wc.Objects().size()));
    ToProto(wc.state(), out->mutable_state());
    return grpc::Status::OK;
  }

  grpc::Status SetPlacementZone(grpc::ServerContext*, const pb::SetPlacementZoneRequest* req,
                                pb::SetPlacementZoneResponse*) override {
    const double v[4] = {req->min_x(), req->min_y(), req->max_x(), req->max_y()};
    for (double x : v)
      if (!std::isfinite(x)) return Invalid("SetPlacementZone: values must be finite");
    if (!(v[0] < v[2] && v[1] < v[3])) return Invalid("SetPlacementZone: need min < max");
    std::lock_guard<std::mutex> lock(s_->mu);
    s_->workcell->SetPlacementZone(Vec3(v[0], v[1], 0), Vec3(v[2], v[3], 0));
    return grpc::Status::OK;
  }

  grpc::Status GetEpisodeMetrics(grpc::ServerContext*, const pb::GetEpisodeMetricsRequest*,
                                 pb::EpisodeMetrics* out) override {
    std::lock_guard<std::mutex> lock(s_->mu);
    ToProto(s_->workcell->metrics(), out);
    out->set_watchdog_stops(s_->watchdog_stops);
    return grpc::Status::OK;
  }

  grpc::Status GetGroundTruth(grpc::ServerContext*, const pb::GetGroundTruthRequest*,
                              pb::GroundTruth* out) override {
    std::lock_guard<std::mutex> lock(s_->mu);
    const sim::Workcell& wc = *s_->workcell;
    ObjectsToProto(wc, out->mutable_objects());
    *out->mutable_history() = {s_->history.begin(), s_->history.end()};
    ToProto(wc.state(), out->mutable_state());
    ToProto(wc.X_WB(), out->mutable_x_wb());
    const sim::TableSpec& table = wc.table();
    if (table.present) {
      out->add_table_center(table.center_x);
      out->add_table_center(table.center_y);
      out->add_table_size(table.size_x);
      out->add_table_size(table.size_y);
      out->set_table_thickness(table.thickness);
    }
    return grpc::Status::OK;
  }

  // SIMULATION ONLY: the given-grasps protocol (sim_driver/grasp_hints.h).
  grpc::Status SimGraspHints(grpc::ServerContext*, const pb::SimGraspHintsRequest* req,
                             pb::SimGraspHintsResponse* out) override {
    std::vector<GraspHintTarget> targets;
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      if (auto st = CollectGraspHintTargets(*s_->workcell, *req, &targets); !st.ok())
        return ToGrpc(st);
    }
    return ToGrpc(SampleGraspHints(targets, *req, out));
  }

  grpc::Status RenderPicture(grpc::ServerContext*, const pb::RenderPictureRequest* req,
                             pb::Picture* out) override {
    const int w = req->width() == 0 ? 800 : req->width();
    const int h = req->height() == 0 ? 600 : req->height();
    if (w < 16 || h < 16 || w > 4096 || h > 4096)
      return Invalid("RenderPicture: width and height must be in [16, 4096]");
    RgbImage img;
    {
      std::lock_guard<std::mutex> lock(s_->mu);
      img = s_->workcell->DrawPicture(w, h);
    }
    // WritePng writes files; the picture travels through a temporary one.
    char path[] = "/tmp/scn_sim_picture_XXXXXX";
    const int fd = ::mkstemp(path);
    if (fd < 0) return grpc::Status(grpc::StatusCode::INTERNAL, "RenderPicture: no temporary file");
    ::close(fd);
    if (auto st = WritePng(path, img); !st.ok()) {
      std::remove(path);
      return ToGrpc(st);
    }
    std::ifstream in(path, std::ios::binary);
    out->set_png(std::string(std::istreambuf_iterator<char>(in), {}));
    std::remove(path);
    return grpc::Status::OK;
  }

 private:
  Shared* s_;
};

}  // namespace

struct SimDriverServer::Impl {
  Shared shared;
  std::unique_ptr<RobotDriverImpl> driver;
  std::unique_ptr<SimControlImpl> control;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
};

absl::StatusOr<std::unique_ptr<SimDriverServer>> SimDriverServer::Start(
    const DriverConfig& config) {
  auto impl = std::make_unique<Impl>();
  impl->shared.config = config;
  SCN_ASSIGN_OR_RETURN(impl->shared.fault, ParseInjectedFault(config.inject_fault));
  if (config.command_timeout_ms < 0)
    return absl::InvalidArgumentError("--command-timeout-ms must be >= 0 (0: no watchdog)");
  SCN_ASSIGN_OR_RETURN(impl->shared.workcell, sim::Workcell::Create(config.workcell));
  sim::SceneSpec spec;
  spec.seed = config.initial_seed;
  spec.num_objects = config.initial_objects;
  spec.objects_dir = config.objects_dir;
  spec.max_footprint_width = config.max_object_width;
  SCN_RETURN_IF_ERROR(impl->shared.workcell->Reset(spec));

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  impl->driver = std::make_unique<RobotDriverImpl>(&impl->shared);
  impl->control = std::make_unique<SimControlImpl>(&impl->shared);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, grpc::InsecureServerCredentials(), &impl->port);
  builder.RegisterService(impl->driver.get());
  builder.RegisterService(impl->control.get());
  builder.SetMaxSendMessageSize(64 << 20);
  if (config.command_timeout_ms > 0) {
    // The watchdog for a caller that hangs with its connection open: HTTP/2
    // pings during calls, the transport (and so the running motion) dropped
    // when one is not answered within the command timeout.
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, config.command_timeout_ms);
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, config.command_timeout_ms);
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 0);
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  }
  impl->server = builder.BuildAndStart();
  if (impl->server == nullptr || impl->port == 0)
    return absl::UnavailableError(absl::StrCat("cannot listen on ", config.listen));
  if (auto* health = impl->server->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus("scn.robot.v1.RobotDriver", true);
    health->SetServingStatus("scn.robot.v1.SimControl", true);
  }
  if (!config.port_file.empty()) {
    const std::string tmp = config.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << "grpc=" << impl->port << "\n";
    }
    std::rename(tmp.c_str(), config.port_file.c_str());
  }
  spdlog::info(
      "listening: {} port={} robot={} objects={} real_time_factor={}", config.listen, impl->port,
      config.workcell.robot_meshes_dir.empty() ? "built-in" : config.workcell.robot_meshes_dir,
      impl->shared.workcell->Objects().size(), config.real_time_factor);
  return std::unique_ptr<SimDriverServer>(new SimDriverServer(std::move(impl)));
}

SimDriverServer::SimDriverServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimDriverServer::~SimDriverServer() { Shutdown(); }
int SimDriverServer::port() const { return impl_->port; }

void SimDriverServer::Shutdown() {
  if (impl_->shared.shutting_down.exchange(true)) return;
  if (auto* health = impl_->server->GetHealthCheckService()) health->SetServingStatus(false);
  impl_->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
}

void SimDriverServer::Wait() { impl_->server->Wait(); }

}  // namespace scn::sim_driver
