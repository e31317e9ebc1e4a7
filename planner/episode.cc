#include "planner/episode.h"

#include <chrono>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/png_writer.h"
#include "core/common/status.h"
#include "core/perception/label_image.h"
#include "planner/frame_check.h"
#include "planner/given_grasps.h"
#include "planner/observe.h"
#include "planner/pictures.h"
#include "core/planning/gripper.h"
#include "spdlog/spdlog.h"

namespace scn::planner {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

const char* CommandName(planning::PolicyCommand::Type type) {
  using T = planning::PolicyCommand::Type;
  switch (type) {
    case T::kNone: return "none";
    case T::kTrajectory: return "trajectory";
    case T::kGripperMove: return "gripper-move";
    case T::kGripperGrasp: return "gripper-grasp";
    case T::kLook: return "look";
    case T::kDone: return "done";
  }
  return "?";
}

}  // namespace

Episode::Episode(client::RobotDriver* driver, planning::RearrangementPolicy* policy,
                 const EpisodeOptions& options, const std::atomic<bool>* stop)
    : driver_(&tracked_),
      policy_(policy),
      options_(options),
      stop_(stop),
      tracked_(driver),
      plan_age_(std::chrono::milliseconds(options.max_plan_age_ms)),
      links_(panda::LinkCollisionModel::BuiltIn()) {}

absl::Status Episode::Run(EpisodeReport* report) {
  const Clock::time_point t0 = Clock::now();
  start_ = t0;
  absl::Status status = Loop(report);
  // A driver that went away: wait for it and go on from where the arm is,
  // if that is where it was (at most a few times an episode).
  for (int recoveries = 0; !status.ok() && IsDriverLost(status) && recoveries < 3; ++recoveries) {
    status = Recover(status, report);
    if (status.ok()) status = Loop(report);
  }
  report->wall_s = Since(t0);
  report->transitions = policy_->transitions();
  report->objects_moved = policy_->objects_done();
  if (!status.ok()) {
    report->outcome = absl::StrCat("error: ", status.ToString());
    // Leave the arm still: an error must not leave a motion running.
    (void)driver_->Stop();
  }
  return status;
}

absl::Status Episode::Loop(EpisodeReport* report) {
  SCN_ASSIGN_OR_RETURN(robot_info_, driver_->GetRobotInfo());
  SCN_ASSIGN_OR_RETURN(camera_, driver_->GetCameraInfo(options_.camera));
  intrinsics_ = camera_.intrinsics;
  // The wrist camera, asked only when the policy looks (a driver without
  // one leaves the looks out).
  if (policy_->options().views > 0 && !wrist_) {
    absl::StatusOr<client::RobotCameraInfo> wrist = driver_->GetCameraInfo("wrist");
    if (wrist.ok()) {
      wrist_ = *std::move(wrist);
    } else {
      spdlog::warn("planner: no wrist camera ({}): no looks", wrist.status().ToString());
    }
  }
  const Clock::time_point t0 = start_;
  size_t perceived_at_transitions = static_cast<size_t>(-1);
  int idle_calls = 0;
  // Numbered on across a driver recovery, which starts the loop again.
  for (int call = static_cast<int>(report->policy_calls.size());
       call < options_.max_policy_calls; ++call) {
    if (stop_ != nullptr && stop_->load()) {
      report->outcome = "stopped";
      return absl::OkStatus();
    }
    const double now_s = Since(t0);
    if (now_s > options_.time_limit_s) {
      report->outcome = "time limit";
      spdlog::warn("planner: time limit of {:.0f} s reached in {}", options_.time_limit_s,
                   planning::PolicyStateName(policy_->state()));
      return absl::OkStatus();
    }
    const Clock::time_point observed = Clock::now();  // what the plan's age counts from
    SCN_ASSIGN_OR_RETURN(client::RobotJointState state, driver_->GetJointState());
    // Nothing is planned from a state outside the arm's limits.
    SCN_RETURN_IF_ERROR(ValidateJointState(state, robot_info_));
    if (observer_ != nullptr) observer_->OnJointState(state);
    planning::PolicyObservation obs;
    obs.time_s = now_s;
    obs.q = state.q;
    obs.finger_width = state.finger_width;
    obs.completed_command_id = completed_id_;
    obs.grasp_succeeded = grasp_verdict_;
    if (wrist_) obs.X_HC_wrist = wrist_->X_HC;
    if (looked_ && looked_id_ == completed_id_) {
      obs.looked_target = &*looked_;
      obs.looked_scene_B = &looked_scene_B_;
    }

    // Perception when the policy picks a target: on entering reach, or when
    // it keeps waiting there.
    planning::Perception perception;
    const size_t transitions = policy_->transitions().size();
    if (policy_->state() == planning::PolicyState::kReach &&
        (transitions != perceived_at_transitions || idle_calls >= 2)) {
      SCN_RETURN_IF_ERROR(Perceive(&perception, report));
      obs.perception = &perception;
      perceived_at_transitions = transitions;
      idle_calls = 0;
    }

    const std::string state_name = planning::PolicyStateName(policy_->state());
    const Clock::time_point tc = Clock::now();
    absl::StatusOr<planning::PolicyCommand> command = policy_->Step(obs);
    PolicyCallRecord rec;
    rec.index = call;
    rec.state = state_name;
    rec.time_s = now_s;
    rec.seconds = Since(tc);
    if (!command.ok()) {
      return absl::Status(command.status().code(),
                          absl::StrCat("policy call ", call, " in ", state_name, ": ",
                                       command.status().message()));
    }
    rec.command = CommandName(command->type);
    rec.purpose = command->purpose;
    rec.robot_time_s = state.stamp_s;
    rec.waypoints = static_cast<int>(command->trajectory.size());
    const std::optional<planning::MppiResult>& mppi = policy_->last_mppi();
    // An MPPI plan: the call ends in reach or place (a call may enter place
    // from lift) with the last plan's trajectory.
    const planning::PolicyState after = policy_->state();
    if ((after == planning::PolicyState::kReach || after == planning::PolicyState::kPlace) &&
        mppi &&
        command->type == planning::PolicyCommand::Type::kTrajectory &&
        mppi->trajectory.size() == command->trajectory.size())
      rec.mppi_configurations = mppi->configurations_checked;
    report->policy_calls.push_back(rec);
    if (observer_ != nullptr) observer_->OnDecision(*policy_, *command, state.q);
    if (options_.pictures && !options_.output_dir.empty()) DrawDecision(call, *command, state.q);
    spdlog::info("planner: call {} in {} took {:.3f} s -> {}{}", call, state_name, rec.seconds,
                 rec.command,
                 rec.waypoints > 0 ? absl::StrCat(" (", rec.waypoints, " waypoints)") : "");
    if (command->type == planning::PolicyCommand::Type::kDone) {
      report->outcome = "done";
      return absl::OkStatus();
    }
    idle_calls = command->type == planning::PolicyCommand::Type::kNone ? idle_calls + 1 : 0;
    if (command->type == planning::PolicyCommand::Type::kTrajectory) {
      double age_s = 0;
      SCN_ASSIGN_OR_RETURN(const bool fresh,
                           plan_age_.Admit(observed, /*discrete=*/command->id > 0, &age_s));
      report->policy_calls.back().plan_age_s = age_s;
      if (!fresh) {
        ++report->late_plans;
        spdlog::warn("planner: call {}'s plan is {:.0f} ms old, over --max-plan-age-ms {}: not "
                     "executed; planning again",
                     call, 1000 * age_s, options_.max_plan_age_ms);
        continue;
      }
    }
    const Clock::time_point te = Clock::now();
    SCN_RETURN_IF_ERROR(Execute(*command, report));
    const double exec_s = Since(te);
    report->execution_s += exec_s;
    // The looks' motions, captures and fusion are their own line of the
    // episode's time (inside reach).
    const bool look = std::string(command->purpose) == "look";
    report->state_seconds[look ? "look" : state_name] += rec.seconds + exec_s;
  }
  report->outcome = "policy call limit";
  return absl::OkStatus();
}

absl::Status Episode::Recover(const absl::Status& lost, EpisodeReport* report) {
  if (options_.driver_recovery.wait.count() <= 0 || (stop_ != nullptr && stop_->load()))
    return lost;
  spdlog::warn("planner: the robot driver was lost ({}); waiting up to {} ms for it",
               lost.ToString(), options_.driver_recovery.wait.count());
  double waited_s = 0;
  absl::StatusOr<client::RobotJointState> now = RecoverDriver(
      tracked_.inner(), tracked_.last_state(), options_.driver_recovery, &waited_s);
  ++report->driver_recoveries;
  if (!now.ok()) {
    return absl::Status(now.status().code(),
                        absl::StrCat(now.status().message(), " [lost: ", lost.message(), "]"));
  }
  // Only a reach plans again from any state; every other state waits on a
  // command the restarted driver no longer runs.
  if (policy_->state() != planning::PolicyState::kReach) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the robot driver restarted during ", planning::PolicyStateName(policy_->state()),
        ": the command it ran is lost; ending the episode [lost: ", lost.message(), "]"));
  }
  tracked_.Rebase(*now);
  spdlog::info("planner: the robot driver answered again after {:.2f} s with the arm where it "
               "was: reading its facts, perceiving again and going on",
               waited_s);
  return absl::OkStatus();
}

absl::Status Episode::Perceive(planning::Perception* perception, EpisodeReport* report) {
  const Clock::time_point t0 = Clock::now();
  client::DepthCaptureRequest capture;
  capture.camera = options_.camera;
  capture.sim_noise = options_.sim_depth_noise;
  capture.sim_noise_seed = options_.noise_seed + report->perceptions;
  capture.sim_segments = options_.given_grasps != nullptr;  // the masks it perceives from
  SCN_ASSIGN_OR_RETURN(client::DepthFrame frame, driver_->CaptureDepth(capture));
  // A corrupt frame ends the episode before anything is planned on it.
  SCN_RETURN_IF_ERROR(ValidateDepthFrame(frame, camera_, robot_info_));
  SCN_ASSIGN_OR_RETURN(Observation obs,
                       options_.given_grasps != nullptr
                           ? options_.given_grasps->Observe(frame, intrinsics_, links_,
                                                            options_.perception,
                                                            report->perceptions)
                           : Observe(frame, intrinsics_, links_, options_.perception));
  const double seconds = Since(t0);
  report->perception_s += seconds;
  if (observer_ != nullptr) observer_->OnPerception(frame, obs.perception);
  std::string sizes;
  for (const perception::Cluster& c : obs.result.clusters)
    absl::StrAppend(&sizes, sizes.empty() ? "" : " ", c.index.size());
  const int index = report->perceptions++;
  report->objects_seen.push_back(static_cast<int>(obs.perception.objects.size()));
  spdlog::info(
      "planner: perception {} in {:.3f} s: {} points, {} robot points removed, {} table, "
      "{} objects ({} points), {} background points",
      index, seconds, obs.result.num_points, obs.result.num_robot_points,
      obs.result.num_table_points, obs.perception.objects.size(), sizes,
      obs.perception.background_B.size() / 3);
  if (options_.pictures && !options_.output_dir.empty()) {
    absl::StatusOr<RgbImage> img = perception::DrawPixelLabels(
        obs.result.pixel_label, obs.frame.intrinsics.width, obs.frame.intrinsics.height);
    if (!img.ok()) spdlog::warn("planner: no perception picture: {}", img.status().ToString());
    if (img.ok()) {
      last_labels_ = *img;
      last_X_BC_ = obs.frame.X_BC;
      const std::string path =
          absl::StrFormat("%s/perception_%03d.png", options_.output_dir, index);
      absl::Status w = WritePng(path, *img);
      if (!w.ok()) spdlog::warn("planner: cannot write {}: {}", path, w.ToString());
    }
  }
  *perception = std::move(obs.perception);
  perception->camera_B = obs.frame.X_BC.translation();
  last_table_B_ = obs.result.table_B;
  last_frame_ = std::move(obs.frame);
  return absl::OkStatus();
}

absl::Status Episode::Look(const planning::PolicyCommand& command, EpisodeReport* report) {
  const Clock::time_point t0 = Clock::now();
  looked_.reset();
  if (!wrist_) return absl::FailedPreconditionError("Episode: a look without a wrist camera");
  client::DepthCaptureRequest capture;
  capture.camera = "wrist";
  capture.sim_noise = options_.sim_depth_noise;
  // Seeds apart from the external frames' (noise_seed + perception index).
  capture.sim_noise_seed = options_.noise_seed + 1000003 * uint64_t(looks_ + 1);
  SCN_ASSIGN_OR_RETURN(client::DepthFrame frame, driver_->CaptureDepth(capture));
  SCN_RETURN_IF_ERROR(ValidateDepthFrame(frame, *wrist_, robot_info_));
  const perception::DepthFrame view = ToPerceptionFrame(frame, wrist_->intrinsics);
  const int index = looks_++;
  const bool same_box = volume_ && volume_box_B_.min == command.look_box_B.min &&
                        volume_box_B_.max == command.look_box_B.max;
  if (!same_box) {
    perception::TsdfOptions o = options_.fusion;
    o.box_B = command.look_box_B;
    SCN_ASSIGN_OR_RETURN(perception::TsdfVolume v, perception::TsdfVolume::Create(o));
    SCN_RETURN_IF_ERROR(
        perception::IntegrateWithoutRobot(last_frame_, links_, options_.perception.robot, &v)
            .status());
    volume_ = std::move(v);
    volume_box_B_ = command.look_box_B;
  }
  SCN_RETURN_IF_ERROR(
      perception::IntegrateWithoutRobot(view, links_, options_.perception.robot, &*volume_)
          .status());
  SCN_ASSIGN_OR_RETURN(perception::FusedSurface surface, volume_->ExtractSurface());
  absl::StatusOr<perception::FusedTarget> target = perception::FusedTargetSurface(
      surface, *volume_, last_table_B_, command.look_target_B, options_.fused_target);
  const double seconds = Since(t0);
  report->perception_s += seconds;
  if (!target.ok()) {
    spdlog::warn("planner: look {} in {:.3f} s: no target in the fused views: {}", index, seconds,
                 target.status().ToString());
    return absl::OkStatus();
  }
  auto rows = [](const PointCloud& c) { return std::vector<float>(c.data(), c.data() + c.size()); };
  planning::ObservedObject o;
  o.points_B = rows(target->points_B);
  o.normals_B = rows(target->normals_B);
  o.inferred_points_B = rows(target->inferred_points_B);
  o.inferred_normals_B = rows(target->inferred_normals_B);
  looked_ = std::move(o);
  looked_scene_B_ = rows(target->others_B);
  looked_id_ = command.id;
  spdlog::info(
      "planner: look {} in {:.3f} s: {} views fused over {} voxels, target {} points "
      "({} seen twice), {} inferred ({} dropped where a view saw), {} beside it",
      index, seconds, volume_->num_views(), volume_->num_voxels(), target->points_B.rows(),
      target->num_multi_view, target->inferred_points_B.rows(), target->num_inferred_dropped,
      target->others_B.rows());
  return absl::OkStatus();
}

void Episode::DrawDecision(int call, const planning::PolicyCommand& command,
                           const panda::JointVector& q) {
  const size_t transitions = policy_->transitions().size();
  if (transitions == drawn_transitions_ || last_labels_.width == 0) return;
  const planning::PolicyState state = policy_->state();
  std::vector<PictureLayer> layers;
  if (gripper_H_.rows() == 0) {
    auto gripper = planning::Gripper::Create(links_, panda::kMaxOpening);
    if (!gripper.ok()) return;
    gripper_H_ = planning::SampleGripperCloud(*gripper, 400, 1);
  }
  const auto& mppi = policy_->last_mppi();
  const bool planned = command.type == planning::PolicyCommand::Type::kTrajectory && mppi &&
                       mppi->trajectory.size() == command.trajectory.size();
  if (state == planning::PolicyState::kReach && planned) {
    layers = MppiLayers(policy_->mppi(), *mppi, q);
    const auto grasps = GraspLayers(gripper_H_, policy_->grasp_plans(), 1);
    layers.insert(layers.begin(), grasps.begin(), grasps.end());
  } else if (state == planning::PolicyState::kGrasp && policy_->grasp()) {
    layers = GraspLayers(gripper_H_, {*policy_->grasp()}, 1);
  } else if (state == planning::PolicyState::kPlace && planned) {
    layers = MppiLayers(policy_->mppi(), *mppi, q);
  } else {
    return;
  }
  drawn_transitions_ = transitions;
  const RgbImage picture = DrawLayers(last_labels_, intrinsics_, last_X_BC_, layers);
  const std::string path = absl::StrFormat("%s/step_%03d_%s.png", options_.output_dir, call,
                                           planning::PolicyStateName(state));
  const absl::Status w = WritePng(path, picture);
  if (!w.ok()) spdlog::warn("planner: cannot write {}: {}", path, w.ToString());
}

absl::Status Episode::Execute(const planning::PolicyCommand& command, EpisodeReport* report) {
  using T = planning::PolicyCommand::Type;
  switch (command.type) {
    case T::kNone:
    case T::kDone:
      return absl::OkStatus();
    case T::kTrajectory: {
      if (command.trajectory.empty()) break;
      std::vector<client::RobotWaypoint> waypoints;
      for (const planning::TrajectoryWaypoint& w : command.trajectory) {
        client::RobotWaypoint rw;
        rw.q = w.q;
        rw.precise = w.precise;
        rw.tolerance_rad = w.precise ? 0.001 : 0.01;
        waypoints.push_back(rw);
      }
      SCN_ASSIGN_OR_RETURN(client::TrajectoryResult r,
                           driver_->ExecuteTrajectory(
                               waypoints, options_.velocity_scale,
                               [this](const client::RobotJointState& progress) {
                                 if (observer_ != nullptr) observer_->OnJointState(progress);
                               }));
      if (observer_ != nullptr) observer_->OnMotion(r);
      ++report->trajectories;
      if (r.status == client::RobotMotionStatus::kCollided) {
        ++report->collided_motions;
        spdlog::warn("planner: the driver reported a collision at waypoint {} ({} contacts)",
                     r.waypoint_index, r.contacts.size());
      } else if (r.status == client::RobotMotionStatus::kStopped) {
        if (stop_ != nullptr && stop_->load()) return absl::OkStatus();
        spdlog::warn("planner: the motion was stopped at waypoint {}", r.waypoint_index);
      }
      break;
    }
    case T::kLook:
      SCN_RETURN_IF_ERROR(Look(command, report));
      break;
    case T::kGripperMove: {
      SCN_ASSIGN_OR_RETURN(client::GripperOutcome g,
                           driver_->GripperMove(command.width, command.speed));
      if (command.width > 0.01) ++report->gripper_opens;
      spdlog::info("planner: gripper to {:.3f} m -> {:.3f} m", command.width, g.width);
      grasp_verdict_.reset();
      break;
    }
    case T::kGripperGrasp: {
      client::GripperGraspRequest grasp;
      grasp.width = command.width;
      grasp.speed = command.speed;
      grasp.force = command.force;
      grasp.epsilon_inner = options_.grasp_epsilon_inner;
      grasp.epsilon_outer = options_.grasp_epsilon_outer;
      SCN_ASSIGN_OR_RETURN(client::GripperOutcome g, driver_->GripperGrasp(grasp));
      ++report->grasps_attempted;
      if (g.grasped) ++report->grasps_succeeded;
      grasp_verdict_ = g.grasped;
      spdlog::info("planner: grasp at {:.3f} m: {} (width {:.3f} m){}", command.width,
                   g.grasped ? "held" : "missed", g.width,
                   g.sim_reason.empty() ? "" : absl::StrCat(" [simulator: ", g.sim_reason, "]"));
      break;
    }
  }
  if (command.id > 0) completed_id_ = command.id;
  return absl::OkStatus();
}

}  // namespace scn::planner
