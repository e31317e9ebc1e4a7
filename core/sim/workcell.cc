#include "core/sim/workcell.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/robot/kinematics.h"
#include "core/sim/internal/bodies.h"
#include "core/sim/internal/motion_state.h"
#include "core/world/scene.h"

namespace scn::sim {
namespace {

using Clock = std::chrono::steady_clock;

std::string ContactKey(const Contact& c) {
  return absl::StrCat(static_cast<int>(c.type), "|", c.link, "|", c.other_link, "|", c.object);
}

}  // namespace

const char* MotionStatusName(MotionStatus status) {
  switch (status) {
    case MotionStatus::kIdle:
      return "idle";
    case MotionStatus::kMoving:
      return "moving";
    case MotionStatus::kReached:
      return "reached";
    case MotionStatus::kStopped:
      return "stopped";
    case MotionStatus::kCollided:
      return "collided";
  }
  return "unknown";
}

const char* ContactTypeName(ContactType type) {
  switch (type) {
    case ContactType::kRobotObject:
      return "robot-object";
    case ContactType::kRobotTable:
      return "robot-table";
    case ContactType::kSelf:
      return "self";
    case ContactType::kHeldObject:
      return "held-object";
    case ContactType::kHeldTable:
      return "held-table";
  }
  return "unknown";
}

Pose Workcell::DefaultBasePose() { return DefaultWorkcellLayout().X_WB; }

SceneVolume Workcell::ReachableRegion() {
  // 0.32 to 0.78 m from the base in the plane: top-down grasps reach it.
  SceneVolume v;
  v.lower = Vec3(-0.10, -0.30, -0.06);
  v.upper = Vec3(0.30, 0.30, 0.30);
  return v;
}

Camera Workcell::DefaultCamera() {
  // From the table's -x side, looking across the objects at the robot, so
  // that the arm is in view (as a real workcell camera would see it).
  return MakeCamera(/*azimuth=*/0.0, /*elevation=*/0.75, /*distance=*/1.7, Vec3(0.25, 0, 0.15));
}

panda::JointVector Workcell::StartConfiguration() {
  panda::JointVector q;
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;  // Franka's "ready" pose
  return q;
}

absl::StatusOr<std::unique_ptr<Workcell>> Workcell::Create(const WorkcellOptions& options) {
  if (!(options.control_rate_hz > 0) || !(options.check_step_m > 0) ||
      !(options.check_step_rad > 0) || !(options.friction_mu > 0) ||
      !std::isfinite(options.control_rate_hz)) {
    return absl::InvalidArgumentError(
        "Workcell: control rate, check steps and friction coefficient must be positive");
  }
  panda::LinkCollisionModel model = panda::LinkCollisionModel::BuiltIn();
  if (!options.robot_meshes_dir.empty()) {
    SCN_ASSIGN_OR_RETURN(model,
                         panda::LinkCollisionModel::LoadMeshDirectory(options.robot_meshes_dir));
  }
  return std::unique_ptr<Workcell>(new Workcell(options, std::move(model)));
}

Workcell::Workcell(const WorkcellOptions& options, panda::LinkCollisionModel model)
    : options_(options), robot_model_(std::move(model)) {
  if (!options_.base_pose_set) options_.X_WB = DefaultBasePose();
  if (!options_.camera_set) options_.camera = DefaultCamera();
  bodies_ = std::make_unique<internal::Bodies>(robot_model_);
  for (const panda::CapsuleSpec& spec : panda::kSelfCollisionCapsules) {
    const Mat3 R = AxisAngle(Vec3::UnitZ(), spec.frame_yaw);
    const Vec3 c(spec.center[0], spec.center[1], spec.center[2]);
    const Vec3 a(spec.axis[0], spec.axis[1], spec.axis[2]);
    panda::Capsule cap;
    cap.p0_L = R * (c - 0.5 * spec.length * a);
    cap.p1_L = R * (c + 0.5 * spec.length * a);
    cap.radius = spec.radius;
    self_capsules_.push_back({static_cast<int>(spec.link), cap});
  }
  q_ = StartConfiguration();
  dq_.setZero();
  ResetEpisode();
  RefreshReach();
}

Workcell::~Workcell() = default;

void Workcell::ResetEpisode() {
  metrics_ = EpisodeMetrics();
  active_pairs_.clear();
  active_events_.clear();
  time_s_ = 0;
  sequence_ = 0;
  motion_.reset();
  last_status_ = MotionStatus::kIdle;
  held_ = -1;
  episode_start_ = Clock::now();
}

void Workcell::AddComputeTime(Clock::time_point since) {
  metrics_.compute_time_s += std::chrono::duration<double>(Clock::now() - since).count();
}

absl::StatusOr<Scene> Workcell::GenerateEpisodeScene(const SceneSpec& spec) {
  if (spec.num_objects < 0 || spec.num_objects > 30) {
    return absl::InvalidArgumentError(
        absl::StrCat("Reset: num_objects must be in [0, 30], got ", spec.num_objects));
  }
  ObjectSourceOptions source_options;
  source_options.objects_dir = spec.objects_dir;
  for (const std::string& name : spec.categories) {
    auto category = CategoryFromName(name);
    if (!category.ok() || *category == ShapeCategory::kUser) {
      return absl::InvalidArgumentError(absl::StrCat("Reset: unknown object category '", name,
                                                     "' (box, cylinder, bowl, mug, bottle, "
                                                     "superquadric, union, convex_hull)"));
    }
    source_options.categories.push_back(*category);
  }
  SCN_ASSIGN_OR_RETURN(auto source, ObjectSource::Create(source_options));
  SceneOptions scene_options;
  const TableLayout layout_table = DefaultWorkcellLayout().table;
  scene_options.table_size_x = layout_table.size_x_m;
  scene_options.table_size_y = layout_table.size_y_m;
  scene_options.volume = ReachableRegion();
  if (!(spec.max_footprint_width >= 0) || !std::isfinite(spec.max_footprint_width)) {
    return absl::InvalidArgumentError("Reset: max_footprint_width must be >= 0 m");
  }
  scene_options.max_footprint_width = spec.max_footprint_width;
  if (spec.num_objects > 0)
    scene_options.min_objects = scene_options.max_objects = spec.num_objects;
  Rng rng(spec.seed);
  return GenerateScene(*source, rng, scene_options);
}

absl::Status Workcell::Reset(const SceneSpec& spec) {
  SCN_ASSIGN_OR_RETURN(Scene scene, GenerateEpisodeScene(spec));
  std::vector<SimObject> objects;
  for (const SceneObject& o : scene.objects) {
    objects.push_back({o.model, internal::MakeBody(o.model->mesh_O), o.X_WO, false});
  }
  // Everything validated: commit.
  objects_ = std::move(objects);
  table_ = TableSpec(DefaultWorkcellLayout().table);
  zone_set_ = false;
  q_ = StartConfiguration();
  dq_.setZero();
  finger_left_ = finger_right_ = 0.5 * panda::kMaxOpening;
  ResetEpisode();
  RefreshReach();
  return absl::OkStatus();
}

void Workcell::ClearScene() {
  objects_.clear();
  ResetEpisode();
  RefreshReach();
}

int Workcell::AddObject(std::shared_ptr<const ObjectModel> model, const Pose& X_WO) {
  SCN_CHECK(model != nullptr);
  auto body = internal::MakeBody(model->mesh_O);
  objects_.push_back({std::move(model), std::move(body), X_WO, false});
  return static_cast<int>(objects_.size()) - 1;
}

void Workcell::SetTable(double center_x, double center_y, double size_x, double size_y) {
  table_.present = size_x > 0 && size_y > 0;
  table_.center_x = center_x;
  table_.center_y = center_y;
  table_.size_x = size_x;
  table_.size_y = size_y;
}

void Workcell::SetPlacementZone(const Vec3& lower_W, const Vec3& upper_W) {
  zone_lower_W_ = lower_W;
  zone_upper_W_ = upper_W;
  zone_set_ = true;
}

bool Workcell::InZone(const Vec3& p_W) const {
  if (zone_set_) {
    return p_W.x() >= zone_lower_W_.x() && p_W.x() <= zone_upper_W_.x() &&
           p_W.y() >= zone_lower_W_.y() && p_W.y() <= zone_upper_W_.y();
  }
  return table_.present && std::abs(p_W.x() - table_.center_x) <= 0.5 * table_.size_x &&
         std::abs(p_W.y() - table_.center_y) <= 0.5 * table_.size_y;
}

absl::Status Workcell::SetJointPositions(const panda::JointVector& q) {
  if (motion_) return absl::FailedPreconditionError("SetJointPositions: a motion is running");
  if (!q.allFinite() || !panda::WithinLimits(q)) {
    return absl::InvalidArgumentError("SetJointPositions: joints must be finite and within limits");
  }
  q_ = q;
  dq_.setZero();
  return absl::OkStatus();
}

RobotState Workcell::state() const {
  RobotState s;
  s.time_s = time_s_;
  s.sequence = sequence_;
  s.q = q_;
  s.dq = dq_;
  s.finger_width = finger_left_ + finger_right_;
  s.status = motion_ ? MotionStatus::kMoving : last_status_;
  s.waypoint_index = motion_ ? motion_->index : -1;
  s.held_object = held_;
  return s;
}

std::array<Pose, panda::kNumLinks> Workcell::LinkPosesAt(const panda::JointVector& q, double left,
                                                         double right) const {
  Pose X_BF[panda::kNumFrames];
  panda::ForwardKinematics(q.data(), 0.0, X_BF);
  std::array<Pose, panda::kNumLinks> X_WL;
  for (int l = 0; l < panda::kNumLinks; ++l) {
    const int f = panda::LinkFrameIndex(static_cast<panda::Link>(l));
    X_WL[l] = f < 0 ? options_.X_WB : options_.X_WB * X_BF[f];
  }
  // Each finger at its own travel along the hand's y axis (the right finger
  // is the left mirrored by Rz(pi), as in the kinematics).
  const Pose& X_WH = X_WL[static_cast<int>(panda::Link::kHand)];
  const Vec3 y_W = X_WH.linear().col(1), z_W = X_WH.linear().col(2);
  const Vec3 base = X_WH.translation() + panda::kFingerOriginZ * z_W;
  Pose X_WLf = X_WH, X_WRf = X_WH;
  X_WLf.translation() = base + left * y_W;
  X_WRf.linear() = X_WH.linear() * AxisAngle(Vec3::UnitZ(), M_PI);
  X_WRf.translation() = base - right * y_W;
  X_WL[static_cast<int>(panda::Link::kLeftFinger)] = X_WLf;
  X_WL[static_cast<int>(panda::Link::kRightFinger)] = X_WRf;
  return X_WL;
}

std::array<Pose, panda::kNumLinks> Workcell::LinkPoses() const {
  return LinkPosesAt(q_, finger_left_, finger_right_);
}

Pose Workcell::TcpPose_W() const { return options_.X_WB * panda::TcpPose(q_); }

Pose Workcell::HeldPose_W(const std::array<Pose, panda::kNumLinks>& X_WL) const {
  return X_WL[static_cast<int>(panda::Link::kHand)] * X_HO_;
}

std::vector<ObjectState> Workcell::Objects() const {
  std::vector<ObjectState> out;
  const auto X_WL = LinkPoses();
  for (int i = 0; i < static_cast<int>(objects_.size()); ++i) {
    ObjectState s;
    s.id = i;
    s.name = objects_[i].model->name;
    s.category = objects_[i].model->category;
    s.X_WO = i == held_ ? HeldPose_W(X_WL) : objects_[i].X_WO;
    s.bounds_O = objects_[i].model->bounds_O;
    s.held = i == held_;
    s.on_floor = objects_[i].on_floor;
    out.push_back(s);
  }
  return out;
}

std::shared_ptr<const ObjectModel> Workcell::ObjectModelOf(int id) const {
  if (id < 0 || id >= static_cast<int>(objects_.size())) return nullptr;
  return objects_[id].model;
}

const EpisodeMetrics& Workcell::metrics() const {
  metrics_.sim_time_s = time_s_;
  metrics_.wall_time_s = std::chrono::duration<double>(Clock::now() - episode_start_).count();
  return metrics_;
}

std::vector<Contact> Workcell::Check(const panda::JointVector& q, double left, double right) const {
  std::vector<Contact> out;
  const auto X_WL = LinkPosesAt(q, left, right);
  for (int l = 0; l < panda::kNumLinks; ++l) {
    const internal::Body& link = bodies_->link(l);
    const char* name = panda::LinkName(static_cast<panda::Link>(l));
    for (int i = 0; i < static_cast<int>(objects_.size()); ++i) {
      if (i == held_ || objects_[i].on_floor) continue;  // the held object is in the hand
      const double d = internal::Penetration(link, X_WL[l], *objects_[i].body, objects_[i].X_WO);
      if (d > 0) out.push_back({ContactType::kRobotObject, name, "", i, d, time_s_});
    }
    // link0 stands on its mount beside the table; it never moves.
    if (l == static_cast<int>(panda::Link::kLink0)) continue;
    const double d = internal::TablePenetration(link, X_WL[l], table_);
    if (d > 0) out.push_back({ContactType::kRobotTable, name, "", -1, d, time_s_});
  }
  if (held_ >= 0) {
    const Pose X_WO = HeldPose_W(X_WL);
    const internal::Body& held = *objects_[held_].body;
    for (int i = 0; i < static_cast<int>(objects_.size()); ++i) {
      if (i == held_ || objects_[i].on_floor) continue;
      const double d = internal::Penetration(held, X_WO, *objects_[i].body, objects_[i].X_WO);
      if (d > 0) out.push_back({ContactType::kHeldObject, "held", "", i, d, time_s_});
    }
    const double d = internal::TablePenetration(held, X_WO, table_);
    if (d > 0) out.push_back({ContactType::kHeldTable, "held", "", -1, d, time_s_});
  }
  const panda::SelfCollisionResult self = self_checker_.Check(q);
  if (self.in_collision) {
    const auto& pairs = self_checker_.pairs();
    for (int k = 0; k < static_cast<int>(pairs.size()); ++k) {
      if (!(self.colliding_pairs >> k & 1)) continue;
      const int a = static_cast<int>(pairs[k].a), b = static_cast<int>(pairs[k].b);
      double depth = 0;
      for (const SelfCapsule& ca : self_capsules_) {
        if (ca.link != a) continue;
        for (const SelfCapsule& cb : self_capsules_) {
          if (cb.link != b) continue;
          panda::Capsule wa = ca.capsule_L, wb = cb.capsule_L;
          wa.p0_L = X_WL[a] * wa.p0_L;
          wa.p1_L = X_WL[a] * wa.p1_L;
          wb.p0_L = X_WL[b] * wb.p0_L;
          wb.p1_L = X_WL[b] * wb.p1_L;
          depth = std::max(depth, -panda::SelfCollisionChecker::Distance(wa, wb));
        }
      }
      out.push_back({ContactType::kSelf, panda::LinkName(pairs[k].a), panda::LinkName(pairs[k].b),
                     -1, std::max(depth, 1e-6), time_s_});
    }
  }
  return out;
}

std::vector<Contact> Workcell::CurrentContacts() const {
  return Check(q_, finger_left_, finger_right_);
}

std::vector<Contact> Workcell::ContactsAt(const panda::JointVector& q) const {
  return Check(q, finger_left_, finger_right_);
}

bool Workcell::RecordContacts(const std::vector<Contact>& contacts,
                              std::vector<Contact>* new_contacts) {
  bool stop = false;
  std::map<std::string, double> now;
  std::map<std::string, int> events;
  for (const Contact& c : contacts) {
    const std::string key = ContactKey(c);
    now[key] = c.depth;
    auto prev = active_pairs_.find(key);
    const int t = static_cast<int>(c.type);
    metrics_.max_depth_by_type[t] = std::max(metrics_.max_depth_by_type[t], c.depth);
    if (prev == active_pairs_.end()) {
      ++metrics_.collisions_by_type[t];
      int index = -1;
      if (metrics_.collisions.size() < 1000) {
        index = static_cast<int>(metrics_.collisions.size());
        metrics_.collisions.push_back({c});
      }
      events[key] = index;
      if (new_contacts) new_contacts->push_back(c);
      stop = true;
    } else {
      const int index = active_events_[key];
      events[key] = index;
      if (index >= 0) {
        double& depth = metrics_.collisions[index].contact.depth;
        depth = std::max(depth, c.depth);
      }
      if (c.depth > prev->second + 1e-3) stop = true;
    }
  }
  active_pairs_ = std::move(now);
  active_events_ = std::move(events);
  return stop && options_.stop_on_collision;
}

void Workcell::RefreshReach() {
  // rho[k]: the farthest geometry of link k+1 from its own origin (links
  // 1..6), and of link7 with the hand, open fingers and a held object.
  std::array<double, panda::kNumJoints> rho{};
  for (int k = 1; k <= 6; ++k) rho[k - 1] = bodies_->link(k).radius;
  const Pose X_7H = [] {
    Pose X = Pose::Identity();
    X.linear() = AxisAngle(Vec3::UnitZ(), panda::kHandYaw);
    X.translation() = Vec3(0, 0, panda::kFlangeOffset);
    return X;
  }();
  double r7 = bodies_->link(7).radius;
  const double hand = X_7H.translation().norm() + bodies_->link(8).radius;
  const double finger = X_7H.translation().norm() + panda::kFingerOriginZ +
                        0.5 * panda::kMaxOpening + bodies_->link(9).radius;
  r7 = std::max({r7, hand, finger});
  if (held_ >= 0) {
    const Vec3 c = X_7H * X_HO_.translation();
    r7 = std::max(r7, c.norm() + objects_[held_].body->radius);
  }
  rho[6] = r7;
  // Joint i moves links i..7; a point of link k is within sum of the joint
  // offsets from i+1 to k plus rho[k] of joint i's axis point.
  for (int i = 0; i < panda::kNumJoints; ++i) {
    double chain = 0, best = 0;
    for (int k = i; k < panda::kNumJoints; ++k) {
      if (k > i) {
        const auto& o = panda::kJointOrigins[k].xyz;
        chain += std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
      }
      best = std::max(best, chain + rho[k]);
    }
    reach_[i] = best;
  }
}

double Workcell::DisplacementBound(const panda::JointVector& dq_abs) const {
  double bound = 0;
  for (int i = 0; i < panda::kNumJoints; ++i) bound += reach_[i] * dq_abs[i];
  return bound;
}

}  // namespace scn::sim
