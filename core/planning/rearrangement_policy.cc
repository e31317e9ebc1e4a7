#include "core/planning/rearrangement_policy.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/voxel_key.h"
#include "core/planning/gripper.h"
#include "core/planning/recording_scorer.h"
#include "core/planning/tcp_line.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"

namespace scn::planning {
namespace {

// The bounds of n x 3 flat points in B.
Aabb BoundsOf(const std::vector<float>& points_B) {
  return ComputeBounds(Eigen::Map<const PointCloud>(
      points_B.data(), static_cast<Eigen::Index>(points_B.size() / 3), 3));
}

// Why grasp selection left a target without a grasp: its points, its
// measured extent, the candidates left at each stage, what refused the arm
// pairs and, with no candidate at all, where the sampler's tries went.
std::string NoGraspDetail(const GraspSelectionStats& stats, int64_t n, int64_t n_measured,
                          const std::vector<float>& measured_B) {
  std::string refused;
  for (const auto& [by, count] : stats.arm_refused_by)
    absl::StrAppend(&refused, refused.empty() ? "; arm refused by " : ", ", by, " ", count);
  const CloudGraspStats& c = stats.sampler;
  if (stats.candidates == 0 && c.first_contacts > 0) {
    absl::StrAppend(&refused, "; sampler: ", c.first_contacts, " first contacts, ", c.too_low,
                    " too low, ", c.no_partner, " without an antipodal partner; ", c.pairs,
                    " pairs, ", c.approaches, " approaches: ", c.from_below, " from below, ",
                    c.below_table, " below the table, ", c.into_target, " into the target",
                    c.closes_on_scene > 0
                        ? absl::StrCat(", ", c.closes_on_scene, " closing on a neighbour")
                        : std::string());
  }
  // Most targets without a candidate are wider than the opening or lower
  // than the pads reach.
  const Vec3 size = BoundsOf(measured_B).extent();
  return absl::StrCat("no grasp found (", n, " object points, ", n_measured, " measured over ",
                      absl::StrFormat("%.3f x %.3f x %.3f", size.x(), size.y(), size.z()),
                      " m in B: ", stats.candidates, " candidates, ", stats.gripper_free,
                      " gripper-free, ", stats.ik_pairs, " IK pairs, ", stats.arm_free,
                      " arm-free", refused, ")");
}

PolicyCommand None() { return PolicyCommand{}; }

// The lift's, the set-down's and the retreat's move, a trajectory command:
// the straight line, as far as it has IK; when not even its first waypoint
// has, the joint-space chord to the end's IK (tcp_line.h).
absl::StatusOr<PolicyCommand> TcpMove(const panda::JointVector& q, const Vec3& delta_B, int n,
                                      const char* purpose) {
  std::string cut_short;
  SCN_ASSIGN_OR_RETURN(std::vector<panda::JointVector> line,
                       TcpLineOrChord(q, delta_B, n, &cut_short));
  if (!cut_short.empty()) spdlog::warn("policy: straight TCP move {}", cut_short);
  PolicyCommand cmd;
  cmd.type = PolicyCommand::Type::kTrajectory;
  for (const panda::JointVector& c : line) cmd.trajectory.push_back({c, false});
  cmd.purpose = purpose;
  return cmd;
}

Pose HandPose(const panda::JointVector& q, double opening) {
  return panda::ForwardKinematics(q, opening)[static_cast<int>(panda::Frame::kHand)];
}

}  // namespace

Vec3 ObservedObject::Centroid() const {
  Vec3 c = Vec3::Zero();
  const size_t n = points_B.size() / 3;
  for (size_t i = 0; i < n; ++i)
    c += Vec3(points_B[3 * i], points_B[3 * i + 1], points_B[3 * i + 2]);
  return n > 0 ? Vec3(c / static_cast<double>(n)) : c;
}

std::vector<float> ObservedObject::SurfacePoints() const {
  std::vector<float> out = points_B;
  out.insert(out.end(), inferred_points_B.begin(), inferred_points_B.end());
  return out;
}

std::vector<float> ObservedObject::SurfaceNormals() const {
  std::vector<float> out = normals_B;
  out.insert(out.end(), inferred_normals_B.begin(), inferred_normals_B.end());
  return out;
}

absl::StatusOr<RearrangementPolicy> RearrangementPolicy::Create(ConfigurationScorer* scorer,
                                                                const PolicyOptions& o) {
  if (scorer == nullptr) return absl::InvalidArgumentError("RearrangementPolicy: no scorer");
  if (!(o.reach_tolerance > 0) || o.approach_waypoints < 1 || o.straight_waypoints < 1 ||
      o.max_no_progress < 1 || o.max_grasp_attempts < 1 || !(o.empty_width >= 0) ||
      !(o.open_width > 0 && o.open_width <= panda::kMaxOpening) || o.max_objects < 0 ||
      !(o.lift_height >= 0) || !(o.retreat_distance >= 0) || o.views < 0 || o.views > 8 ||
      !(o.look_margin >= 0) || !(o.placed_share >= 0 && o.placed_share <= 1) ||
      !(o.placed_voxel_m > 0) || o.retry_left < 0) {
    return absl::InvalidArgumentError(
        "RearrangementPolicy: reach_tolerance > 0; waypoint counts, max_no_progress and "
        "max_grasp_attempts >= 1; open_width in (0, 0.08]; lift, retreat, max_objects, "
        "look_margin, retry_left >= 0; views in [0, 8]; placed_share in [0, 1]; "
        "placed_voxel_m > 0");
  }
  SCN_ASSIGN_OR_RETURN(
      Thresholds thresholds,
      ResolveThresholds(o.thresholds, scorer->threshold(), scorer->threshold_source(),
                        scorer->question_thresholds()));
  PolicyOptions resolved = o;
  resolved.grasp.gripper_threshold = thresholds.gripper_pose;
  resolved.grasp.configuration_threshold = thresholds.configuration;
  resolved.placement.object_pose_threshold = thresholds.object_pose;
  resolved.placement.configuration_threshold = thresholds.configuration;
  resolved.mppi.collision_threshold = thresholds.mppi;
  SCN_ASSIGN_OR_RETURN(MppiPlanner mppi, MppiPlanner::Create(resolved.mppi));
  SCN_ASSIGN_OR_RETURN(GraspSelector grasps, GraspSelector::Create(*scorer, resolved.grasp));
  std::optional<GraspSelector> grasps_looked;
  if (o.views > 0) {
    // With looks most grasps close on two measured faces: those go first.
    GraspSelectionOptions looked = resolved.grasp;
    looked.measured_contacts_first = true;
    if (o.pad_contacts_with_looks) looked.sampler.predict_pad_contacts = true;
    looked.gripper_links = o.gripper_links_with_looks;
    SCN_ASSIGN_OR_RETURN(grasps_looked, GraspSelector::Create(*scorer, looked));
  }
  RearrangementPolicy policy(scorer, resolved, std::move(mppi), std::move(grasps),
                             std::move(grasps_looked));
  policy.thresholds_ = std::move(thresholds);
  return policy;
}

RearrangementPolicy::RearrangementPolicy(ConfigurationScorer* scorer, const PolicyOptions& options,
                                         MppiPlanner mppi, GraspSelector grasps,
                                         std::optional<GraspSelector> grasps_looked)
    : scorer_(scorer),
      checks_(std::make_unique<TablePlaneScorer>(scorer)),
      options_(options),
      mppi_(std::move(mppi)),
      grasps_(std::move(grasps)),
      grasps_looked_(std::move(grasps_looked)) {}

void RearrangementPolicy::Transition(PolicyState to, TransitionCause cause,
                                     const std::string& detail, double time_s) {
  transitions_.push_back({state_, to, cause, detail, time_s, object_index_});
  spdlog::info("policy: object {} {} -> {} at {:.3f} s: {}", object_index_, PolicyStateName(state_),
               PolicyStateName(to), time_s, detail);
  state_ = to;
  phases_ = {};
  no_progress_ = 0;
  mppi_.Reset();
}

void RearrangementPolicy::NextObject(TransitionCause cause, const std::string& detail,
                                     double time_s) {
  // Where the target was seen when selected (looks change its cloud, not
  // where the next external view will see it).
  const bool left_unmoved = cause == TransitionCause::kNoGraspFound ||
                            cause == TransitionCause::kGraspMissed ||
                            cause == TransitionCause::kNoProgress;
  if (target_) {
    LeftObject entry = retrying_.value_or(LeftObject{});
    if (left_unmoved && entry.retries < options_.retry_left) {
      entry.seen_at_B = target_seen_at_B_;
      entry.sim_object_id = target_->sim_object_id;
      entry.placed_before = objects_done_;
      left_.push_back(entry);
    } else {
      done_places_B_.push_back(target_seen_at_B_);
      if (target_->sim_object_id >= 0) done_sim_ids_.push_back(target_->sim_object_id);
    }
  }
  retrying_.reset();
  target_.reset();
  grasp_plans_.clear();
  grasp_.reset();
  held_ = {};
  placements_.clear();
  grasp_attempts_ = 0;
  missed_axes_B_.clear();
  Transition(PolicyState::kReach, cause, detail, time_s);  // recorded for the object left
  ++object_index_;
}

PolicyCommand RearrangementPolicy::Discrete(PolicyCommand command) {
  // Every gripper command is an event in a recording: the simulator moves
  // objects only at them, and a labeller matches the n-th one to the
  // driver's n-th world snapshot.
  if (command.type == PolicyCommand::Type::kGripperGrasp) {
    MarkEvent(scorer_, kEventGripperClose);
  } else if (command.type == PolicyCommand::Type::kGripperMove) {
    MarkEvent(scorer_, kEventGripperOpen);
  }
  command.id = next_id_++;
  pending_ = command.id;
  return command;
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::Step(const PolicyObservation& obs) {
  if (!obs.q.allFinite() || !std::isfinite(obs.finger_width) || !std::isfinite(obs.time_s)) {
    return absl::InvalidArgumentError("RearrangementPolicy::Step: non-finite observation");
  }
  if (!start_q_) start_q_ = obs.q;
  switch (state_) {
    case PolicyState::kReach:
      return StepReach(obs);
    case PolicyState::kGrasp:
      return StepGrasp(obs);
    case PolicyState::kLift:
      return StepLift(obs);
    case PolicyState::kPlace:
      return StepPlace(obs);
    case PolicyState::kRelease:
      return StepRelease(obs);
    case PolicyState::kDone:
      break;
  }
  PolicyCommand done;
  done.type = PolicyCommand::Type::kDone;
  return done;
}

absl::Status RearrangementPolicy::SelectTarget(const Perception& perception, double time_s,
                                               bool* found) {
  (void)time_s;
  *found = false;
  if (options_.max_objects > 0 && object_index_ >= options_.max_objects) return absl::OkStatus();
  // With placed_claims_nearest, each placed object claims its nearest
  // perceived object within its extent (placed_ is empty otherwise).
  std::vector<uint8_t> claimed(perception.objects.size(), 0);
  for (const PlacedObject& placed : placed_) {
    int nearest = -1;
    double best = std::max(options_.object_match_distance, placed.radius_m);
    for (size_t i = 0; i < perception.objects.size(); ++i) {
      const ObservedObject& o = perception.objects[i];
      if (o.points_B.empty()) continue;
      const double d = (o.Centroid() - placed.seen_at_B).norm();
      if (d < best) {
        best = d;
        nearest = static_cast<int>(i);
      }
    }
    if (nearest >= 0) claimed[size_t(nearest)] = 1;
  }
  // An untried object first; else one left unmoved whose neighbours have
  // changed since (another object placed), retry_left times at most; else,
  // with retry_left_when_idle, one left unmoved with nothing placed since.
  int pick = -1, retry_pick = -1, retry_entry = -1, idle_pick = -1, idle_entry = -1;
  for (size_t i = 0; i < perception.objects.size() && pick < 0; ++i) {
    const ObservedObject& o = perception.objects[i];
    if (o.points_B.size() < 6 || o.normals_B.size() != o.points_B.size()) continue;
    const Vec3 c = o.Centroid();
    bool done =
        claimed[i] || (o.sim_object_id >= 0 &&
                       std::count(done_sim_ids_.begin(), done_sim_ids_.end(), o.sim_object_id) > 0);
    for (const Vec3& p : done_places_B_) done = done || IsSeenAt(c, p);
    done = done || OnAPlacedObject(o.points_B);
    if (done) continue;
    const int left = LeftIndexOf(o);
    if (left < 0) {
      pick = static_cast<int>(i);
    } else if (retry_pick < 0 && left_[left].placed_before < objects_done_) {
      retry_pick = static_cast<int>(i);
      retry_entry = left;
    } else if (idle_pick < 0 && options_.retry_left_when_idle) {
      idle_pick = static_cast<int>(i);
      idle_entry = left;
    }
  }
  if (pick < 0 && retry_pick < 0 && idle_pick >= 0) {
    retry_pick = idle_pick;
    retry_entry = idle_entry;
  }
  if (pick < 0 && retry_pick >= 0) {
    pick = retry_pick;
    retrying_ = left_[retry_entry];
    ++retrying_->retries;
    left_.erase(left_.begin() + retry_entry);
    spdlog::info("policy: object {}: taken again (try {} after it was left; {} placed since)",
                 object_index_, retrying_->retries + 1, objects_done_ - retrying_->placed_before);
  }
  if (pick < 0) return absl::OkStatus();
  TakeScene(perception, pick);
  target_ = perception.objects[pick];  // before the scene: its note names the target
  target_seen_at_B_ = target_->Centroid();
  {
    // Where the target is against the nearest place an object was put: a
    // placed object taken again shows here as a small distance.
    const Vec3& c = target_seen_at_B_;
    double nearest = std::numeric_limits<double>::infinity();
    for (const Vec3& p : done_places_B_) nearest = std::min(nearest, (p - c).norm());
    spdlog::info(
        "policy: object {}: target of {} points at ({:.3f}, {:.3f}, {:.3f}) in B, {:.3f} m "
        "from the nearest place done",
        object_index_, target_->points_B.size() / 3, c.x(), c.y(), c.z(), nearest);
  }
  camera_B_ = perception.camera_B;
  looks_done_ = 0;
  looks_wanted_ = options_.look_when == PolicyOptions::LookWhen::kAlways;
  looks_over_ = false;
  phases_.look = LookPhase::kPlan;
  // The looks' volume, the same for every look at this target: its
  // observed and inferred extent when selected, grown, from just under the
  // table top.
  look_box_B_ = BoundsOf(target_->SurfacePoints());
  look_box_B_.min -= Vec3::Constant(options_.look_margin);
  look_box_B_.max += Vec3::Constant(options_.look_margin);
  look_box_B_.min.z() = std::min(look_box_B_.min.z(), table_z_ - 0.01);
  SCN_RETURN_IF_ERROR(SetSceneCloud(/*with_table=*/true));
  *found = true;
  return absl::OkStatus();
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::MppiStep(
    const PolicyObservation& obs, const std::vector<panda::JointVector>& goals, double opening,
    bool* reached, int* goal) {
  *reached = false;
  for (size_t g = 0; g < goals.size(); ++g) {
    if ((goals[g] - obs.q).cwiseAbs().maxCoeff() < options_.reach_tolerance) {
      *reached = true;
      *goal = static_cast<int>(g);
      return None();
    }
  }
  TagQuestions(scorer_, QuestionKinds::All(QuestionKind::kMppiRollouts));
  SCN_ASSIGN_OR_RETURN(MppiResult plan, mppi_.Plan(*checks_, obs.q, goals, opening, held_, X_HO_));
  no_progress_ = plan.trajectory.empty() ? no_progress_ + 1 : 0;
  PolicyCommand cmd;
  cmd.type = PolicyCommand::Type::kTrajectory;
  for (const auto& q : plan.trajectory) cmd.trajectory.push_back({q, false});
  last_mppi_ = std::move(plan);
  return cmd;
}

std::vector<TrajectoryWaypoint> RearrangementPolicy::ApproachLine(const panda::JointVector& q_now,
                                                                  bool reverse) const {
  const panda::JointVector& q_from = reverse ? grasp_->q_grasp : grasp_->q_pregrasp;
  const panda::JointVector& q_to = reverse ? grasp_->q_pregrasp : grasp_->q_grasp;
  std::vector<TrajectoryWaypoint> out;
  // MPPI's goal test and a miss's stop leave the arm up to reach_tolerance
  // per joint from q_from: centimetres beside the line at the TCP.
  if ((q_now - q_from).cwiseAbs().maxCoeff() > 1e-3) out.push_back({q_from, true});
  const Vec3 delta_B = panda::TcpPose(q_to).translation() - panda::TcpPose(q_from).translation();
  const int n = options_.approach_waypoints;
  auto line = StraightTcpLine(q_from, delta_B, n);
  if (!line.ok()) {  // the joint-space chord between the two checked solutions
    spdlog::warn("policy: {}; the approach follows the joint-space line",
                 std::string(line.status().message()));
    line = JointChord(q_from, q_to, n);
  }
  for (const panda::JointVector& c : *line) out.push_back({c, true});
  return out;
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepReach(const PolicyObservation& obs) {
  if (!target_) {
    if (clearing_view_) return StepClearView(obs);
    if (obs.perception == nullptr) return None();  // wait for perception
    bool found = false;
    SCN_RETURN_IF_ERROR(SelectTarget(*obs.perception, obs.time_s, &found));
    if (found) view_cleared_ = false;  // the next "none left" may again be the arm's shadow
    if (!found && StartClearView(obs, *obs.perception)) return StepClearView(obs);
    if (!found) {
      Transition(PolicyState::kDone, TransitionCause::kNoObjectsLeft,
                 absl::StrCat("no objects left (", objects_done_, " moved, ", object_index_,
                              " attempted)"),
                 obs.time_s);
      PolicyCommand done;
      done.type = PolicyCommand::Type::kDone;
      return done;
    }
  }
  if (grasp_plans_.empty() && options_.views > 0 && looks_wanted_ && !looks_over_) {
    PolicyCommand look;
    SCN_ASSIGN_OR_RETURN(const bool looking, StepLook(obs, &look));
    if (looking) return look;
  }
  if (grasp_plans_.empty()) {
    // Observed and inferred surface: from one view the far faces a grasp
    // closes on are only inferred.
    const std::vector<float> points_B = target_->SurfacePoints();
    const std::vector<float> normals_B = target_->SurfaceNormals();
    const int64_t n = static_cast<int64_t>(points_B.size() / 3);
    TargetSurface surface;
    surface.points_B = points_B.data();
    surface.normals_B = normals_B.data();
    surface.n = n;
    surface.n_measured = static_cast<int64_t>(target_->points_B.size() / 3);
    surface.table_z = table_z_;
    surface.scene = {scene_B_.data(), static_cast<int64_t>(scene_B_.size() / 3)};
    if (options_.given_grasps) surface.given_candidates_B = &target_->given_grasps_B;
    GraspSelectionStats stats;
    // The gripper is checked against the scene without the table: the
    // sampler tests it against the perceived plane exactly (table_clearance),
    // which no cloud-based checker resolves as finely (pads 5 mm above the
    // table read as contact). The arm at the grasp and pre-grasp is scored
    // in the same scene (the hand is as near the table as the gripper), its
    // links tested against the plane by checks_ (TablePlaneScorer); the
    // reach after selection keeps the table in its scene.
    // (gripper_check_with_table keeps the table's points: a checker trained
    // only on scenes with a table may read their absence as obstacles.)
    const bool swap = !options_.gripper_check_with_table || options_.gripper_check_with_target;
    if (swap) {
      SCN_RETURN_IF_ERROR(SetSceneCloud(
          options_.gripper_check_with_table,
          options_.gripper_check_with_target ? TargetInScene::kMeasured : TargetInScene::kNone));
    }
    // With the target in the gripper's scene, the arm is checked without it
    // (its fingers stand around the target at the grasp).
    std::function<absl::Status()> arm_scene;
    if (options_.gripper_check_with_target) {
      arm_scene = [this] { return SetSceneCloud(options_.gripper_check_with_table); };
    }
    // Grasp selection's pose batch holds, per candidate, the grasp, the
    // pre-grasp and approach_checks poses between them (grasp_selection.h).
    QuestionKinds grasp_kinds;
    grasp_kinds.poses.assign(2 + options_.grasp.approach_checks, QuestionKind::kGripperApproach);
    grasp_kinds.poses[0] = QuestionKind::kGripperAtGrasp;
    grasp_kinds.configurations = {QuestionKind::kArmAtGrasp};
    TagQuestions(scorer_, std::move(grasp_kinds));
    GraspSelector& selector = looks_over_ && grasps_looked_ ? *grasps_looked_ : grasps_;
    absl::StatusOr<std::vector<GraspPlan>> plans = selector.Select(
        *checks_, obs.q, surface, Rng::Mix(options_.seed, 16 * object_index_ + grasp_attempts_),
        &stats, arm_scene);
    // The reach's scene (with the table, and the target when it avoids it).
    const bool reach_scene = options_.reach_avoids_target && plans.ok() && !plans->empty();
    if (swap || reach_scene) {
      SCN_RETURN_IF_ERROR(SetSceneCloud(
          /*with_table=*/true, reach_scene ? TargetInScene::kSurface : TargetInScene::kNone));
    }
    if (!plans.ok()) return plans.status();
    grasp_plans_ = *std::move(plans);
    // A miss says the closing axis met faces other than those the cloud
    // suggested (an inferred far face is a guess): a retry closes across
    // another axis when the plans offer one.
    std::vector<GraspPlan> other_axis;
    for (const GraspPlan& p : grasp_plans_) {
      const Vec3 y = p.grasp.X_BH.linear().col(1);
      bool similar = false;
      for (const Vec3& a : missed_axes_B_)
        similar = similar || std::abs(a.dot(y)) > std::cos(options_.retry_axis_change_rad);
      if (!similar) other_axis.push_back(p);
    }
    if (!other_axis.empty()) grasp_plans_ = std::move(other_axis);
    if (grasp_plans_.empty() && WantLooks("the external view gave it no grasp")) return None();
    if (grasp_plans_.empty()) {
      // The counts per stage say which check removed every candidate.
      NextObject(TransitionCause::kNoGraspFound,
                 NoGraspDetail(stats, n, surface.n_measured, target_->points_B),
                 obs.time_s);
      return None();
    }
    mppi_.Reset();
  }
  if (phases_.reach == ReachPhase::kOpenGripper) {
    phases_.reach = ReachPhase::kMppiToPregrasp;
    if (obs.finger_width < options_.open_width - 0.005) {
      PolicyCommand open;
      open.type = PolicyCommand::Type::kGripperMove;
      open.width = options_.open_width;
      open.speed = options_.gripper_speed;
      open.purpose = "open for the reach";
      return Discrete(open);
    }
  }
  if (Waiting(obs)) return None();
  std::vector<panda::JointVector> goals;
  for (const auto& p : grasp_plans_) goals.push_back(p.q_pregrasp);
  bool reached = false;
  int goal = -1;
  SCN_ASSIGN_OR_RETURN(PolicyCommand cmd,
                       MppiStep(obs, goals, options_.open_width, &reached, &goal));
  cmd.purpose = "reach";
  if (reached) {
    // From here on the fingers go around the target: out of the scene.
    if (options_.reach_avoids_target) SCN_RETURN_IF_ERROR(SetSceneCloud(/*with_table=*/true));
    grasp_ = grasp_plans_[goal];
    // What the grasp expects, to compare with what the gripper meets.
    const CloudGrasp& g = grasp_->grasp;
    auto touch = [](const Vec3& p, bool inferred) {
      return absl::StrFormat("%s (%.3f, %.3f, %.3f)", inferred ? "inferred" : "measured", p.x(),
                             p.y(), p.z());
    };
    Transition(
        PolicyState::kGrasp, TransitionCause::kPregraspReached,
        absl::StrFormat("pre-grasp %d reached: width %.4f m, antipodal %.1f deg, collision "
                        "p %.3f (gripper %.3f, arm %.3f at %s), left %s, right %s in B",
                        goal, g.width, g.antipodal_angle * 180 / M_PI, grasp_->max_probability,
                        grasp_->gripper_probability, grasp_->arm_probability,
                        RobotCollisionChecker::LinkColumnName(grasp_->arm_link).c_str(),
                        touch(g.touch1_B, g.touch1_inferred), touch(g.touch2_B, g.touch2_inferred)),
        obs.time_s);
    return StepGrasp(obs);
  }
  if (no_progress_ >= options_.max_no_progress) {
    NextObject(TransitionCause::kNoProgress,
               absl::StrCat("no progress for ", no_progress_, " MPPI calls toward the pre-grasp"),
               obs.time_s);
    return None();
  }
  return cmd;
}

void RearrangementPolicy::TakeScene(const Perception& perception, int target) {
  // The scene: the background, the table and every object but the target.
  scene_B_ = perception.background_B;
  for (size_t i = 0; i < perception.objects.size(); ++i) {
    if (static_cast<int>(i) == target) continue;
    const auto& pts = perception.objects[i].points_B;
    scene_B_.insert(scene_B_.end(), pts.begin(), pts.end());
  }
  table_B_ = perception.table_B;
  table_z_ = perception.table_z;
  // Links below the table top are tested against the perceived plane, for
  // every checker alike (table_plane_scorer.h).
  checks_->SetTable(options_.table_plane_check ? TablePlane::FromCloud(table_B_, table_z_)
                                               : std::nullopt);
}

bool RearrangementPolicy::IsSeenAt(const Vec3& centroid_B, const Vec3& done_B) const {
  const double d = options_.object_match_distance;
  if (!options_.placed_match_xy) return (centroid_B - done_B).norm() < d;
  // An object released above its rest falls straight down: a placement
  // whose lowest free sample was centimetres up (a checker that calls poses
  // near the table colliding) lands that much lower than where its centroid
  // was put. So the match is in x-y, and anywhere below (or up to the match
  // distance above) where it was put.
  return (centroid_B - done_B).head<2>().norm() < d && centroid_B.z() < done_B.z() + d;
}

bool RearrangementPolicy::OnAPlacedObject(const std::vector<float>& points_B) const {
  if (options_.placed_share <= 0 || placed_voxels_B_.empty() || points_B.empty()) return false;
  const double v = options_.placed_voxel_m;
  int64_t on = 0;
  const int64_t n = static_cast<int64_t>(points_B.size() / 3);
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 p(points_B[3 * i], points_B[3 * i + 1], points_B[3 * i + 2]);
    bool near = false;
    // The voxel and its 26 neighbours: within one voxel of a placed point.
    for (int dx = -1; dx <= 1 && !near; ++dx)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dz = -1; dz <= 1 && !near; ++dz)
          near = placed_voxels_B_.count(VoxelKeyOf(p + v * Vec3(dx, dy, dz), v)) > 0;
    on += near;
  }
  return on >= options_.placed_share * n;
}

int RearrangementPolicy::LeftIndexOf(const ObservedObject& o) const {
  const Vec3 c = o.Centroid();
  for (size_t k = 0; k < left_.size(); ++k) {
    const LeftObject& l = left_[k];
    if (o.sim_object_id >= 0 && l.sim_object_id >= 0) {
      if (o.sim_object_id == l.sim_object_id) return static_cast<int>(k);
    } else if ((l.seen_at_B - c).norm() < options_.object_match_distance) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

bool RearrangementPolicy::StartClearView(const PolicyObservation& obs,
                                         const Perception& perception) {
  if (!options_.clear_view_before_done || view_cleared_ || !start_q_) return false;
  // max_objects moved: done by choice, not for want of a target.
  if (options_.max_objects > 0 && object_index_ >= options_.max_objects) return false;
  if ((obs.q - *start_q_).cwiseAbs().maxCoeff() < options_.reach_tolerance) return false;
  // MPPI back among everything perceived: no target, every object in.
  TakeScene(perception, /*target=*/-1);
  if (scene_B_.empty() && table_B_.empty()) return false;
  if (!SetSceneCloud(/*with_table=*/true).ok()) return false;
  spdlog::info("policy: no object left in view ({} moved, {} attempted); back to the start "
               "configuration, clear of the camera, to look again",
               objects_done_, object_index_);
  clearing_view_ = true;
  mppi_.Reset();
  no_progress_ = 0;
  return true;
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepClearView(const PolicyObservation& obs) {
  if (Waiting(obs)) return None();
  bool reached = false;
  int goal = -1;
  SCN_ASSIGN_OR_RETURN(PolicyCommand cmd,
                       MppiStep(obs, {*start_q_}, obs.finger_width, &reached, &goal));
  if (reached || no_progress_ >= options_.max_no_progress) {
    if (!reached) spdlog::info("policy: no MPPI progress toward the start configuration");
    // The next perception (the episode perceives after two idle calls)
    // decides: a target, or done.
    clearing_view_ = false;
    view_cleared_ = true;
    return None();
  }
  cmd.purpose = "clear the view";
  return cmd;
}

bool RearrangementPolicy::WantLooks(const char* why) {
  if (options_.views == 0 || looks_wanted_ || looks_over_) return false;
  spdlog::info("policy: object {}: {}: looking", object_index_, why);
  looks_wanted_ = true;
  return true;
}

absl::StatusOr<bool> RearrangementPolicy::StepLook(const PolicyObservation& obs,
                                                   PolicyCommand* command) {
  for (;;) {
    if (phases_.look == LookPhase::kFused) {
      if (Waiting(obs)) {
        *command = None();
        return true;
      }
      if (obs.looked_target == nullptr) {
        spdlog::warn("policy: object {}: look {} brought no fused target; no more looks",
                     object_index_, looks_done_);
        looks_done_ = options_.views;
      } else {
        // The fused views replace what the first view saw; the simulation
        // extras stay the target's.
        const ObservedObject& fused = *obs.looked_target;
        spdlog::info(
            "policy: object {}: look {} fused: {} measured points ({} before), {} "
            "inferred ({} before)",
            object_index_, looks_done_, fused.points_B.size() / 3, target_->points_B.size() / 3,
            fused.inferred_points_B.size() / 3, target_->inferred_points_B.size() / 3);
        target_->points_B = fused.points_B;
        target_->normals_B = fused.normals_B;
        target_->inferred_points_B = fused.inferred_points_B;
        target_->inferred_normals_B = fused.inferred_normals_B;
        if (options_.scene_from_looks && obs.looked_scene_B != nullptr) {
          std::vector<float> scene;
          for (size_t i = 0; i + 2 < scene_B_.size(); i += 3) {
            const Vec3 p(scene_B_[i], scene_B_[i + 1], scene_B_[i + 2]);
            if (look_box_B_.Contains(p)) continue;
            scene.insert(scene.end(), scene_B_.begin() + i, scene_B_.begin() + i + 3);
          }
          const size_t outside = scene.size() / 3;
          scene.insert(scene.end(), obs.looked_scene_B->begin(), obs.looked_scene_B->end());
          spdlog::info(
              "policy: object {}: the scene's {} points in the looks' volume replaced "
              "by {} fused points beside the target",
              object_index_, scene_B_.size() / 3 - outside, obs.looked_scene_B->size() / 3);
          scene_B_ = std::move(scene);
        }
      }
      phases_.look = LookPhase::kPlan;
    }
    if (phases_.look == LookPhase::kPlan) {
      if (looks_done_ >= options_.views || !obs.X_HC_wrist.has_value()) {
        if (!obs.X_HC_wrist.has_value()) spdlog::warn("policy: no wrist camera: no looks");
        looks_over_ = true;
        SCN_RETURN_IF_ERROR(SetSceneCloud(/*with_table=*/true));  // the target out again
        return false;
      }
      look_goals_ = ViewpointConfigurations(target_seen_at_B_, camera_B_, looks_done_,
                                            *obs.X_HC_wrist, obs.q, options_.viewpoints);
      ++looks_done_;
      if (look_goals_.empty()) {
        spdlog::info("policy: object {}: no IK for viewpoint {}; skipped", object_index_,
                     looks_done_ - 1);
        continue;
      }
      // The arm goes around the target on the way: it is in the scene.
      SCN_RETURN_IF_ERROR(SetSceneCloud(/*with_table=*/true, TargetInScene::kSurface));
      mppi_.Reset();
      no_progress_ = 0;
      phases_.look = LookPhase::kMppiToView;
    }
    bool reached = false;
    int goal = -1;
    SCN_ASSIGN_OR_RETURN(PolicyCommand cmd,
                         MppiStep(obs, look_goals_, obs.finger_width, &reached, &goal));
    if (reached) {
      PolicyCommand look;
      look.type = PolicyCommand::Type::kLook;
      look.purpose = "look";
      look.look_target_B = target_seen_at_B_;
      look.look_box_B = look_box_B_;
      phases_.look = LookPhase::kFused;
      *command = Discrete(std::move(look));
      return true;
    }
    if (no_progress_ >= options_.max_no_progress) {
      spdlog::info("policy: object {}: no MPPI progress toward viewpoint {}; skipped",
                   object_index_, looks_done_ - 1);
      phases_.look = LookPhase::kPlan;
      continue;
    }
    cmd.purpose = "look";
    *command = std::move(cmd);
    return true;
  }
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepGrasp(const PolicyObservation& obs) {
  if (phases_.grasp == GraspPhase::kApproach) {  // the straight approach, precise
    PolicyCommand cmd;
    cmd.type = PolicyCommand::Type::kTrajectory;
    cmd.trajectory = ApproachLine(obs.q, /*reverse=*/false);
    cmd.purpose = "approach";
    phases_.grasp = GraspPhase::kClose;
    return Discrete(std::move(cmd));
  }
  if (Waiting(obs)) return None();
  if (phases_.grasp == GraspPhase::kClose) {
    PolicyCommand close;
    close.type = PolicyCommand::Type::kGripperGrasp;
    close.width = grasp_->grasp.width;
    close.speed = options_.gripper_speed;
    close.force = options_.grasp_force;
    close.purpose = "close";
    phases_.grasp = GraspPhase::kCheckHeld;
    return Discrete(close);
  }
  if (phases_.grasp == GraspPhase::kBackOut || phases_.grasp == GraspPhase::kRetryOrGiveUp)
    return StepMissedGrasp(obs);
  const bool held = obs.grasp_succeeded.value_or(true) && obs.finger_width >= options_.empty_width;
  if (!held) {
    // A miss leaves the fingers around the target, which is not in the
    // scene the MPPI checks (the hand must reach it): open and back out
    // along the approach before planning again.
    missed_width_ = obs.finger_width;
    phases_.grasp = GraspPhase::kBackOut;
    PolicyCommand open;
    open.type = PolicyCommand::Type::kGripperMove;
    open.width = options_.open_width;
    open.speed = options_.gripper_speed;
    open.purpose = "open after a miss";
    return Discrete(open);
  }
  // The object rides in the hand from now on: its cloud in its own frame O
  // (B's axes at the centroid), X_HO from the hand pose at the grasp.
  const Vec3 c = target_->Centroid();
  std::vector<float> cloud_O = target_->SurfacePoints();  // its hidden bottom meets the table
  for (size_t i = 0; i < cloud_O.size(); ++i) cloud_O[i] -= static_cast<float>(c[i % 3]);
  SCN_ASSIGN_OR_RETURN(
      held_, scorer_->AddObject(cloud_O.data(), static_cast<int64_t>(cloud_O.size() / 3)));
  // Kept for the placed-cloud test only (off: nothing to keep or insert).
  if (options_.placed_share > 0) held_cloud_O_ = cloud_O;
  held_radius_m_ = 0;
  for (size_t i = 0; i + 2 < cloud_O.size(); i += 3) {
    held_radius_m_ =
        std::max(held_radius_m_, Vec3(cloud_O[i], cloud_O[i + 1], cloud_O[i + 2]).norm());
  }
  X_BO_rest_ = Pose(Eigen::Translation3d(c));
  // Where the external view saw it, in O: a placed or dropped object is
  // matched against the next view there (the fused cloud's centroid after
  // a look lies centimetres from what one view sees; zero without looks).
  seen_O_ = target_seen_at_B_ - c;
  X_HO_ = HandPose(obs.q, obs.finger_width).inverse() * X_BO_rest_;
  Transition(PolicyState::kLift, TransitionCause::kGrasped,
             absl::StrFormat("grasped at width %.4f m", obs.finger_width), obs.time_s);
  return StepLift(obs);
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepMissedGrasp(const PolicyObservation& obs) {
  // Open: back to the pre-grasp on the approach's line.
  if (phases_.grasp == GraspPhase::kBackOut) {
    phases_.grasp = GraspPhase::kRetryOrGiveUp;
    PolicyCommand back;
    back.type = PolicyCommand::Type::kTrajectory;
    back.trajectory = ApproachLine(obs.q, /*reverse=*/true);
    back.purpose = "back out after a miss";
    return Discrete(std::move(back));
  }
  ++grasp_attempts_;
  missed_axes_B_.push_back(grasp_->grasp.X_BH.linear().col(1));
  if (grasp_attempts_ >= options_.max_grasp_attempts) {
    NextObject(TransitionCause::kGraspMissed,
               absl::StrFormat("fingers closed on nothing (width %.4f m), %d attempts used",
                               missed_width_, grasp_attempts_),
               obs.time_s);
  } else {
    if (options_.look_when == PolicyOptions::LookWhen::kNoGraspOrMiss)
      WantLooks("a grasp on it missed");
    grasp_plans_.clear();  // select again from the same observation (or the looks')
    grasp_.reset();
    Transition(PolicyState::kReach, TransitionCause::kGraspMissed,
               absl::StrFormat("fingers closed on nothing (width %.4f m)", missed_width_),
               obs.time_s);
  }
  return None();
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepLift(const PolicyObservation& obs) {
  if (phases_.lift == LiftPhase::kLift) {
    phases_.lift = LiftPhase::kSelectPlacements;
    auto lift =
        TcpMove(obs.q, Vec3(0, 0, options_.lift_height), options_.straight_waypoints, "lift");
    if (lift.ok()) return Discrete(*std::move(lift));
    spdlog::warn("policy: no IK for the lift ({}); placing from here",
                 std::string(lift.status().message()));
  }
  if (Waiting(obs)) return None();
  PlacementStats stats;
  // The scene without the table (the other objects, the background): what
  // placement_clearance keeps the object clear of.
  PlacementScene keep_clear;
  keep_clear.points_B = scene_B_.data();
  keep_clear.n = static_cast<int64_t>(scene_B_.size() / 3);
  keep_clear.object_radius_m = held_radius_m_;
  TagQuestions(scorer_, {{QuestionKind::kPlacementObjectPoses}, {QuestionKind::kPlacementArm}});
  SCN_ASSIGN_OR_RETURN(placements_, SelectPlacements(*checks_, obs.q, held_, X_HO_, X_BO_rest_,
                                                     obs.finger_width, options_.placement,
                                                     Rng::Mix(options_.seed, 1000 + object_index_),
                                                     &stats, &keep_clear));
  if (placements_.empty()) {
    RememberDroppedHere(obs);
    Transition(PolicyState::kRelease, TransitionCause::kNoPlacementFound,
               absl::StrCat("no placement found (", stats.samples, " samples, ", stats.object_free,
                            " free, ", stats.ik_solutions, " IK solutions)"),
               obs.time_s);
    return StepRelease(obs);
  }
  Transition(PolicyState::kPlace, TransitionCause::kLifted,
             absl::StrCat("lifted; ", placements_.size(), " placements"), obs.time_s);
  return StepPlace(obs);
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepPlace(const PolicyObservation& obs) {
  if (obs.finger_width < options_.empty_width) {
    const std::string detail =
        absl::StrFormat("object dropped (fingers at %.4f m)", obs.finger_width);
    if (++grasp_attempts_ >= options_.max_grasp_attempts) {
      NextObject(TransitionCause::kObjectDropped,
                 absl::StrCat(detail, ", ", grasp_attempts_, " attempts used"), obs.time_s);
      return None();
    }
    target_.reset();  // its cloud is stale: select it again from the next perception
    grasp_plans_.clear();
    grasp_.reset();
    held_ = {};
    placements_.clear();
    Transition(PolicyState::kReach, TransitionCause::kObjectDropped, detail, obs.time_s);
    return None();
  }
  std::vector<panda::JointVector> goals;
  for (const auto& p : placements_) goals.push_back(p.q);
  bool reached = false;
  int goal = -1;
  SCN_ASSIGN_OR_RETURN(PolicyCommand cmd, MppiStep(obs, goals, obs.finger_width, &reached, &goal));
  cmd.purpose = "place";
  if (reached) {
    // Set down from where the hand is (MPPI stops within reach_tolerance of
    // the goal), only over a placement clear of the scene.
    lower_by_m_ = 0;
    if (options_.place_lower_to_m > 0 && placements_[goal].clear) {
      const double above_rest_m = (HandPose(obs.q, obs.finger_width) * X_HO_).translation().z() -
                                  X_BO_rest_.translation().z();
      lower_by_m_ = std::max(0.0, above_rest_m - options_.place_lower_to_m);
    }
    // Where the object is put: the placement, less the set-down.
    Pose X_BO = placements_[goal].X_BO;
    X_BO.translation().z() -= lower_by_m_;
    const Vec3 put_B = X_BO * seen_O_;
    done_places_B_.push_back(put_B);
    if (options_.placed_claims_nearest) placed_.push_back({put_B, held_radius_m_});
    for (size_t i = 0; i + 2 < held_cloud_O_.size(); i += 3) {
      const Vec3 p_B = X_BO * Vec3(held_cloud_O_[i], held_cloud_O_[i + 1], held_cloud_O_[i + 2]);
      placed_voxels_B_.insert(VoxelKeyOf(p_B, options_.placed_voxel_m));
    }
    ++objects_done_;
    Transition(PolicyState::kRelease, TransitionCause::kPlacementReached,
               absl::StrFormat("placement %d reached (seen centroid to (%.3f, %.3f, %.3f) in B)",
                               goal, put_B.x(), put_B.y(), put_B.z()),
               obs.time_s);
    return StepRelease(obs);
  }
  if (no_progress_ >= options_.max_no_progress) {
    RememberDroppedHere(obs);
    Transition(PolicyState::kRelease, TransitionCause::kNoProgress,
               absl::StrCat("no progress for ", no_progress_, " MPPI calls toward a placement"),
               obs.time_s);
    return StepRelease(obs);
  }
  return cmd;
}

absl::Status RearrangementPolicy::SetSceneCloud(bool with_table, TargetInScene target) {
  std::vector<float> all = scene_B_;
  if (target == TargetInScene::kSurface && target_) {
    const std::vector<float> t = target_->SurfacePoints();
    all.insert(all.end(), t.begin(), t.end());
  } else if (target == TargetInScene::kMeasured && target_) {
    all.insert(all.end(), target_->points_B.begin(), target_->points_B.end());
  }
  // Without the table nothing may be left (a lone object on the table): a
  // scorer takes no empty scene, so the table stays in then.
  const bool table_in = with_table || all.empty();
  if (table_in) all.insert(all.end(), table_B_.begin(), table_B_.end());
  // What the cloud holds, for a recording scorer's labels.
  SceneNote note;
  note.with_table = table_in;
  note.target = target == TargetInScene::kSurface && target_    ? SceneTarget::kSurface
                : target == TargetInScene::kMeasured && target_ ? SceneTarget::kMeasured
                                                                : SceneTarget::kNone;
  note.has_target = target_.has_value();
  if (target_) note.target_centroid_B = target_->Centroid();
  NoteNextScene(scorer_, note);
  return scorer_->SetScene(all.data(), static_cast<int64_t>(all.size() / 3));
}

void RearrangementPolicy::RememberDroppedHere(const PolicyObservation& obs) {
  // Released away from a placement, the object comes to rest under the hand
  // (at about its old centroid height): that is where perception will see
  // it next, and it must not be picked again as a new object.
  Vec3 c = HandPose(obs.q, obs.finger_width) * X_HO_ * seen_O_;
  c.z() = X_BO_rest_.translation().z() + seen_O_.z();
  done_places_B_.push_back(c);
}

absl::StatusOr<PolicyCommand> RearrangementPolicy::StepRelease(const PolicyObservation& obs) {
  if (phases_.release == ReleasePhase::kLower) {
    phases_.release = ReleasePhase::kOpen;
    const double down_m = std::exchange(lower_by_m_, 0.0);
    if (down_m > 0) {
      auto lower = TcpMove(obs.q, Vec3(0, 0, -down_m), options_.straight_waypoints, "set down");
      if (lower.ok()) return Discrete(*std::move(lower));
      spdlog::warn("policy: no IK for the set-down ({}); released here",
                   std::string(lower.status().message()));
    }
  }
  if (Waiting(obs)) return None();
  if (phases_.release == ReleasePhase::kOpen) {
    PolicyCommand open;
    open.type = PolicyCommand::Type::kGripperMove;
    open.width = options_.open_width;
    open.speed = options_.gripper_speed;
    open.purpose = "release";
    phases_.release = ReleasePhase::kRetreat;
    return Discrete(open);
  }
  if (Waiting(obs)) return None();
  if (phases_.release == ReleasePhase::kRetreat) {
    phases_.release = ReleasePhase::kForgetObject;
    const Vec3 approach_B = HandPose(obs.q, obs.finger_width).linear().col(2);
    auto retreat = TcpMove(obs.q, -options_.retreat_distance * approach_B,
                           options_.straight_waypoints, "retreat");
    if (retreat.ok()) return Discrete(*std::move(retreat));
    spdlog::warn("policy: no IK for the retreat ({})", std::string(retreat.status().message()));
  }
  if (Waiting(obs)) return None();
  if (held_.valid()) {  // out of the hand: the scorer need not keep it
    const absl::Status st = scorer_->ReleaseObject(held_);
    if (!st.ok()) spdlog::warn("policy: releasing the held object: {}", std::string(st.message()));
  }
  NextObject(TransitionCause::kReleased, "released", obs.time_s);
  return None();
}

}  // namespace scn::planning
