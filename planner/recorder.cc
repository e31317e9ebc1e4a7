#include "planner/recorder.h"

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/robot/kinematics.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "planner/pictures.h"
#include "spdlog/spdlog.h"

namespace scn::planner {
namespace {

using Clock = std::chrono::steady_clock;
constexpr char kBase[] = "base";
constexpr char kWorld[] = "world";
constexpr char kCamera[] = "camera";

uint64_t NowNs() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

void SetStamp(google::protobuf::Timestamp* t, uint64_t ns) {
  t->set_seconds(static_cast<int64_t>(ns / 1000000000ull));
  t->set_nanos(static_cast<int32_t>(ns % 1000000000ull));
}

void SetPose(foxglove::Pose* out, const Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  out->mutable_position()->set_x(X.translation().x());
  out->mutable_position()->set_y(X.translation().y());
  out->mutable_position()->set_z(X.translation().z());
  out->mutable_orientation()->set_x(q.x());
  out->mutable_orientation()->set_y(q.y());
  out->mutable_orientation()->set_z(q.z());
  out->mutable_orientation()->set_w(q.w());
}

void SetColor(foxglove::Color* c, double r, double g, double b, double a = 1) {
  c->set_r(r);
  c->set_g(g);
  c->set_b(b);
  c->set_a(a);
}

void AddTransform(foxglove::FrameTransforms* tfs, const std::string& parent,
                  const std::string& child, const Pose& X_PC, uint64_t ns) {
  foxglove::FrameTransform* t = tfs->add_transforms();
  SetStamp(t->mutable_timestamp(), ns);
  t->set_parent_frame_id(parent);
  t->set_child_frame_id(child);
  const Eigen::Quaterniond q(X_PC.rotation());
  t->mutable_translation()->set_x(X_PC.translation().x());
  t->mutable_translation()->set_y(X_PC.translation().y());
  t->mutable_translation()->set_z(X_PC.translation().z());
  t->mutable_rotation()->set_x(q.x());
  t->mutable_rotation()->set_y(q.y());
  t->mutable_rotation()->set_z(q.z());
  t->mutable_rotation()->set_w(q.w());
}

// A cloud's message but its points: x, y, z float32, 12 bytes apart, in
// `frame`. The points follow as pieces (ProtobufChannels::WriteWithBytes),
// straight from the caller's arrays.
foxglove::PointCloud CloudHead(const char* frame, uint64_t ns) {
  foxglove::PointCloud msg;
  SetStamp(msg.mutable_timestamp(), ns);
  msg.set_frame_id(frame);
  SetPose(msg.mutable_pose(), Pose::Identity());
  msg.set_point_stride(12);
  const char* names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    foxglove::PackedElementField* f = msg.add_fields();
    f->set_name(names[i]);
    f->set_offset(4 * i);
    f->set_type(foxglove::PackedElementField::FLOAT32);
  }
  return msg;
}
constexpr int kPointCloudDataField = foxglove::PointCloud::kDataFieldNumber;
// float32 little-endian, as the fields say (the hosts here are).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "PointCloud data is little-endian");

ProtobufChannels::Piece Points(const std::vector<float>& xyz) {
  return {xyz.data(), (xyz.size() / 3) * 12};
}

foxglove::SceneEntity* Entity(foxglove::SceneUpdate* u, const std::string& id, const char* frame,
                              uint64_t ns) {
  foxglove::SceneEntity* e = u->add_entities();
  SetStamp(e->mutable_timestamp(), ns);
  e->set_frame_id(frame);
  e->set_id(id);
  return e;
}

void AddLine(foxglove::SceneEntity* e, const std::vector<Vec3>& points_B, double thickness,
             double r, double g, double b, double a) {
  if (points_B.size() < 2) return;
  foxglove::LinePrimitive* l = e->add_lines();
  l->set_type(foxglove::LinePrimitive::LINE_STRIP);
  SetPose(l->mutable_pose(), Pose::Identity());
  l->set_thickness(thickness);
  for (const Vec3& p : points_B) {
    foxglove::Point3* q = l->add_points();
    q->set_x(p.x());
    q->set_y(p.y());
    q->set_z(p.z());
  }
  SetColor(l->mutable_color(), r, g, b, a);
}

// The Panda frame that carries each link's geometry ("base" for link0).
std::string LinkFrame(panda::Link link) {
  const int f = panda::LinkFrameIndex(link);
  return f < 0 ? std::string(kBase) : panda::FrameName(static_cast<panda::Frame>(f));
}

}  // namespace

absl::StatusOr<std::unique_ptr<EpisodeRecorder>> EpisodeRecorder::Create(
    const RecorderOptions& options, const panda::LinkCollisionModel& links) {
  record::McapWriterOptions w;
  w.library = "scn_planner";
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<record::McapWriter> writer,
                       record::McapWriter::Create(options.path, w));
  std::unique_ptr<EpisodeRecorder> r(new EpisodeRecorder(options, std::move(writer)));
  SCN_RETURN_IF_ERROR(r->WriteLinks(links));
  return r;
}

EpisodeRecorder::EpisodeRecorder(const RecorderOptions& options,
                                 std::unique_ptr<record::McapWriter> writer)
    : options_(options), writer_(std::move(writer)), channels_(writer_.get()) {}

EpisodeRecorder::~EpisodeRecorder() { (void)Close(); }

void EpisodeRecorder::Guarded(const char* what, const std::function<absl::Status()>& body) {
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_ || !error_.ok()) return;
  const Clock::time_point t0 = Clock::now();
  absl::Status s = body();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  seconds_ += seconds;
  seconds_by_call_[what] += seconds;
  if (!s.ok()) {
    error_ = absl::Status(s.code(), absl::StrCat("recording ", what, ": ", s.message()));
    spdlog::error("planner: {}; the recording stops here", error_.ToString());
  }
}

absl::Status EpisodeRecorder::WriteLinks(const panda::LinkCollisionModel& links) {
  const uint64_t ns = NowNs();
  foxglove::SceneUpdate u;
  for (int i = 0; i < panda::kNumLinks; ++i) {
    const panda::Link link = static_cast<panda::Link>(i);
    const TriangleMesh& mesh = links.shape(link).mesh_L;
    if (mesh.empty()) continue;
    foxglove::SceneEntity* e = Entity(&u, panda::LinkName(link), "", ns);
    e->set_frame_id(LinkFrame(link));
    e->set_frame_locked(true);  // follows its frame's transforms
    foxglove::TriangleListPrimitive* t = e->add_triangles();
    SetPose(t->mutable_pose(), Pose::Identity());
    for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
      foxglove::Point3* p = t->add_points();
      p->set_x(mesh.vertices(v, 0));
      p->set_y(mesh.vertices(v, 1));
      p->set_z(mesh.vertices(v, 2));
    }
    for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
      for (int k = 0; k < 3; ++k) t->add_indices(static_cast<uint32_t>(mesh.faces(f, k)));
    SetColor(t->mutable_color(), 0.93, 0.55, 0.15);  // the Panda's links in orange
  }
  return channels_.Write("/robot/links", u, ns, ns);
}

absl::Status EpisodeRecorder::WriteTransforms(const panda::JointVector& q, double opening,
                                              int64_t stamp_ns) {
  const uint64_t ns = NowNs();
  const std::array<Pose, panda::kNumFrames> X_BF = panda::ForwardKinematics(q, opening);
  foxglove::FrameTransforms tfs;
  AddTransform(&tfs, kWorld, kBase, options_.X_WB, ns);
  for (int f = 0; f < panda::kNumFrames; ++f)
    AddTransform(&tfs, kBase, panda::FrameName(static_cast<panda::Frame>(f)), X_BF[f], ns);
  if (have_camera_) AddTransform(&tfs, kBase, kCamera, X_BC_, ns);
  return channels_.Write("/tf", tfs, ns, stamp_ns > 0 ? static_cast<uint64_t>(stamp_ns) : ns);
}

void EpisodeRecorder::OnJointState(const client::RobotJointState& state) {
  Guarded("joint state", [&]() -> absl::Status {
    // Motion progress arrives at the controller's rate: thin it.
    const Clock::time_point now = Clock::now();
    if (options_.joint_state_rate_hz > 0 &&
        now - last_state_ < std::chrono::duration<double>(1.0 / options_.joint_state_rate_hz) &&
        state.status == client::RobotMotionStatus::kMoving)
      return absl::OkStatus();
    last_state_ = now;
    return WriteTransforms(state.q, state.finger_width, state.wall_time_ns);
  });
}

void EpisodeRecorder::OnPerception(const client::DepthFrame& frame,
                                   const planning::Perception& perception) {
  Guarded("perception", [&]() -> absl::Status {
    const uint64_t ns = NowNs();
    X_BC_ = frame.X_BC;
    have_camera_ = true;
    SCN_RETURN_IF_ERROR(
        WriteTransforms(frame.state.q, frame.state.finger_width, frame.state.wall_time_ns));
    foxglove::RawImage image;
    SetStamp(image.mutable_timestamp(), ns);
    image.set_frame_id(kCamera);
    image.set_width(frame.image.width);
    image.set_height(frame.image.height);
    image.set_encoding("32FC1");
    image.set_step(4 * frame.image.width);
    SCN_RETURN_IF_ERROR(channels_.WriteWithBytes(
        "/camera/depth", image, foxglove::RawImage::kDataFieldNumber,
        {{frame.image.depth.data(), frame.image.depth.size() * sizeof(float)}}, ns, ns));

    std::vector<ProtobufChannels::Piece> scene = {Points(perception.table_B),
                                                  Points(perception.background_B)};
    std::vector<ProtobufChannels::Piece> objects, completed;
    for (const planning::ObservedObject& o : perception.objects) {
      scene.push_back(Points(o.points_B));
      objects.push_back(Points(o.points_B));
      completed.push_back(Points(o.inferred_points_B));
    }
    const foxglove::PointCloud head = CloudHead(kBase, ns);
    SCN_RETURN_IF_ERROR(
        channels_.WriteWithBytes("/perception/scene", head, kPointCloudDataField, scene, ns, ns));
    SCN_RETURN_IF_ERROR(channels_.WriteWithBytes("/perception/objects", head, kPointCloudDataField,
                                                 objects, ns, ns));
    SCN_RETURN_IF_ERROR(channels_.WriteWithBytes("/perception/completed", head,
                                                 kPointCloudDataField, completed, ns, ns));
    objects_ = perception.objects;
    target_written_ = false;
    table_z_ = perception.table_z;
    if (!zone_written_) {
      // The zone as placement uses it: the given box, or the table less its margin.
      const planning::PlacementOptions& p = options_.placement;
      double x0 = p.zone_x_min, x1 = p.zone_x_max, y0 = p.zone_y_min, y1 = p.zone_y_max;
      if (x0 >= x1 || y0 >= y1) {
        x0 = p.table.center_B.x() - p.table.size_x / 2 + p.edge_margin;
        x1 = p.table.center_B.x() + p.table.size_x / 2 - p.edge_margin;
        y0 = p.table.center_B.y() - p.table.size_y / 2 + p.edge_margin;
        y1 = p.table.center_B.y() + p.table.size_y / 2 - p.edge_margin;
      }
      foxglove::SceneUpdate u;
      foxglove::CubePrimitive* c = Entity(&u, "zone", kBase, ns)->add_cubes();
      SetPose(c->mutable_pose(),
              Pose(Eigen::Translation3d((x0 + x1) / 2, (y0 + y1) / 2, table_z_ + 0.002)));
      c->mutable_size()->set_x(x1 - x0);
      c->mutable_size()->set_y(y1 - y0);
      c->mutable_size()->set_z(0.004);
      SetColor(c->mutable_color(), 0.2, 0.4, 1.0, 0.25);
      SCN_RETURN_IF_ERROR(channels_.Write("/planner/zone", u, ns, ns));
      zone_written_ = true;
    }
    return WriteSimTruth();
  });
}

void EpisodeRecorder::OnDecision(const planning::RearrangementPolicy& policy,
                                 const planning::PolicyCommand& command,
                                 const panda::JointVector& q) {
  Guarded("decision", [&]() -> absl::Status {
    const uint64_t ns = NowNs();
    const std::vector<planning::PolicyTransition>& transitions = policy.transitions();
    for (; transitions_logged_ < transitions.size(); ++transitions_logged_) {
      const planning::PolicyTransition& t = transitions[transitions_logged_];
      foxglove::Log log;
      SetStamp(log.mutable_timestamp(), ns);
      log.set_level(foxglove::Log::INFO);
      log.set_name("policy");
      log.set_message(absl::StrCat(planning::PolicyStateName(t.from), " -> ",
                                   planning::PolicyStateName(t.to), " (",
                                   planning::TransitionCauseName(t.cause), ", object ", t.object,
                                   "): ", t.detail));
      SCN_RETURN_IF_ERROR(channels_.Write("/planner/log", log, ns, ns));
    }

    // Grasps: drawn again when the plans or the chosen grasp change.
    const std::vector<planning::GraspPlan>& plans = policy.grasp_plans();
    const std::optional<planning::GraspPlan>& chosen = policy.grasp();
    Vec3 chosen_at = Vec3::Zero();
    if (chosen) chosen_at = chosen->grasp.X_BH.translation();
    else if (!plans.empty()) chosen_at = plans[0].grasp.X_BH.translation();
    if (!plans.empty() && (plans.size() != grasp_plans_drawn_ || chosen_at != grasp_drawn_)) {
      grasp_plans_drawn_ = plans.size();
      grasp_drawn_ = chosen_at;
      foxglove::SceneUpdate u;
      foxglove::SceneEntity* e = Entity(&u, "grasps", kBase, ns);
      auto arrow = [&](const Pose& X_BH, bool bold) {
        // The approach: 10 cm along the hand's z onto the grasp. An arrow
        // points along its pose's x: turn x onto the hand's z.
        const Pose X_BA = X_BH * Eigen::Translation3d(0, 0, -0.1) *
                          Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY());
        foxglove::ArrowPrimitive* a = e->add_arrows();
        SetPose(a->mutable_pose(), X_BA);
        a->set_shaft_length(0.08);
        a->set_shaft_diameter(bold ? 0.008 : 0.003);
        a->set_head_length(0.02);
        a->set_head_diameter(bold ? 0.02 : 0.008);
        if (bold) SetColor(a->mutable_color(), 0.1, 0.85, 0.25);
        else SetColor(a->mutable_color(), 0.55, 0.85, 0.6, 0.6);
      };
      for (const planning::GraspPlan& p : plans) arrow(p.grasp.X_BH, false);
      arrow(chosen ? chosen->grasp.X_BH : plans[0].grasp.X_BH, true);
      SCN_RETURN_IF_ERROR(channels_.Write("/planner/grasps", u, ns, ns));
      if (!target_written_) {
        // The target: the perceived object nearest the best grasp.
        const planning::ObservedObject* target = nullptr;
        double best = 1e9;
        for (const planning::ObservedObject& o : objects_) {
          const double d = (o.Centroid() - chosen_at).norm();
          if (d < best) best = d, target = &o;
        }
        if (target != nullptr) {
          SCN_RETURN_IF_ERROR(channels_.WriteWithBytes(
              "/perception/target", CloudHead(kBase, ns), kPointCloudDataField,
              {Points(target->points_B), Points(target->inferred_points_B)}, ns, ns));
          target_written_ = true;
        }
      }
    }

    // MPPI: the call's rollouts and its plan, when this call planned.
    const std::optional<planning::MppiResult>& mppi = policy.last_mppi();
    if (command.type == planning::PolicyCommand::Type::kTrajectory && mppi &&
        mppi->trajectory.size() == command.trajectory.size() && !command.trajectory.empty()) {
      foxglove::SceneUpdate u;
      foxglove::SceneEntity* e = Entity(&u, "mppi", kBase, ns);
      const std::vector<PictureLayer> layers = MppiLayers(policy.mppi(), *mppi, q);
      for (size_t i = 0; i < layers.size(); ++i) {
        const bool plan = i + 1 == layers.size();  // MppiLayers puts the plan last
        if (plan) AddLine(e, layers[i].points_B, 0.006, 0.9, 0.1, 0.1, 1.0);
        else AddLine(e, layers[i].points_B, 0.0015, 0.6, 0.6, 0.6, 0.5);
      }
      SCN_RETURN_IF_ERROR(channels_.Write("/planner/mppi", u, ns, ns));
    }
    return absl::OkStatus();
  });
}

void EpisodeRecorder::OnMotion(const client::TrajectoryResult& result) {
  Guarded("motion", [&]() -> absl::Status {
    const uint64_t ns = NowNs();
    SCN_RETURN_IF_ERROR(WriteTransforms(result.final_state.q, result.final_state.finger_width,
                                        result.final_state.wall_time_ns));
    if (!result.contacts.empty() || had_contacts_) {
      foxglove::SceneUpdate u;
      if (result.contacts.empty()) {
        foxglove::SceneEntityDeletion* d = u.add_deletions();
        SetStamp(d->mutable_timestamp(), ns);
        d->set_id("contacts");
      } else {
        // A contact names its link, not its point: the sphere sits at the
        // link frame's origin at the motion's end (the held object's at the
        // TCP), its size grows with depth.
        const std::array<Pose, panda::kNumFrames> X_BF =
            panda::ForwardKinematics(result.final_state.q, result.final_state.finger_width);
        foxglove::SceneEntity* e = Entity(&u, "contacts", kBase, ns);
        for (const client::SimContact& c : result.contacts) {
          // The held object's contacts sit at the TCP (it is between the fingers).
          const std::string& link = c.link == "held" ? std::string("tcp") : c.link;
          Vec3 p_B = Vec3::Zero();  // link0: the base
          for (int f = 0; f < panda::kNumFrames; ++f)
            if (link == panda::FrameName(static_cast<panda::Frame>(f))) p_B = X_BF[f].translation();
          foxglove::SpherePrimitive* s = e->add_spheres();
          SetPose(s->mutable_pose(), Pose(Eigen::Translation3d(p_B)));
          const double d = 0.02 + 4 * std::max(0.0, c.depth_m);
          s->mutable_size()->set_x(d);
          s->mutable_size()->set_y(d);
          s->mutable_size()->set_z(d);
          SetColor(s->mutable_color(), 1.0, 0.1, 0.6, 0.8);
        }
      }
      had_contacts_ = !result.contacts.empty();
      SCN_RETURN_IF_ERROR(channels_.Write("/planner/contacts", u, ns, ns));
    }
    return WriteSimTruth();
  });
}

void EpisodeRecorder::OnSceneSent(const float* cloud_B, int64_t n) {
  Guarded("service scene", [&]() -> absl::Status {
    const uint64_t ns = NowNs();
    return channels_.WriteWithBytes("/service/scene", CloudHead(kBase, ns), kPointCloudDataField,
                                    {{cloud_B, static_cast<size_t>(std::max<int64_t>(n, 0)) * 12}},
                                    ns, ns);
  });
}

absl::Status EpisodeRecorder::WriteSimTruth() {
  if (!options_.sim_truth) return absl::OkStatus();
  absl::StatusOr<client::SimGroundTruth> truth = options_.sim_truth();
  if (!truth.ok()) {
    // The driver stopped offering it: a recording without /sim/ is still whole.
    spdlog::warn("planner: recording: no ground truth ({}); /sim/ stops", truth.status().ToString());
    options_.sim_truth = nullptr;
    return absl::OkStatus();
  }
  const uint64_t ns = NowNs();
  foxglove::SceneUpdate u;
  foxglove::SceneEntity* e = Entity(&u, "objects", kWorld, ns);
  for (const client::SimObjectTruth& o : truth->objects) {
    foxglove::CubePrimitive* c = e->add_cubes();
    const Vec3 center_O = o.bounds_O.center();
    SetPose(c->mutable_pose(), o.X_WO * Eigen::Translation3d(center_O));
    const Vec3 size = o.bounds_O.extent();
    c->mutable_size()->set_x(size.x());
    c->mutable_size()->set_y(size.y());
    c->mutable_size()->set_z(size.z());
    SetColor(c->mutable_color(), 0.2, 0.9, 0.9, 0.3);
  }
  return channels_.Write("/sim/objects", u, ns, ns);
}

absl::Status EpisodeRecorder::Close() {
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_) return error_;
  closed_ = true;
  const absl::Status s = writer_->Close();
  if (error_.ok() && !s.ok()) error_ = s;
  return error_;
}

double EpisodeRecorder::seconds() const {
  std::lock_guard<std::mutex> lock(mu_);
  return seconds_;
}

std::map<std::string, double> EpisodeRecorder::seconds_by_call() const {
  std::lock_guard<std::mutex> lock(mu_);
  return seconds_by_call_;
}

record::McapWriterStats EpisodeRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return writer_->stats();
}

}  // namespace scn::planner
