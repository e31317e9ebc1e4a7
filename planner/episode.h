// One rearrangement episode: the loop that ties the robot driver, the
// perception pipeline, the collision service (through a ConfigurationScorer)
// and the rearrangement policy:
//   joint state (+ a depth frame when the policy needs perception)
//   -> RearrangementPolicy::Step -> the command executed on the driver
//   -> repeat, until the policy is done, the time limit, a stop request, or
//   an error.
// MPPI trajectories are executed to their end before the next policy call
// (each plan is collision-checked over its whole length); discrete commands
// (approach, lift, retreat, gripper) complete before the next call too.
//
// Every driver call has the client's deadline; a driver or service that
// goes away ends the episode with its error (UNAVAILABLE, DEADLINE_EXCEEDED)
// after the clients' own retries, never a hang.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/common/png_writer.h"
#include "client/robot_driver.h"
#include "core/perception/fused_target.h"
#include "core/perception/perceive.h"
#include "core/perception/tsdf_fusion.h"
#include "core/planning/rearrangement_policy.h"
#include "planner/driver_recovery.h"
#include "planner/episode_observer.h"
#include "planner/episode_report.h"
#include "planner/plan_age.h"

namespace scn::planner {

class GivenGrasps;

struct EpisodeOptions {
  double time_limit_s = 600;
  int max_policy_calls = 2000;
  double velocity_scale = 1.0;
  // A grasp holds when the fingers stop within [width - inner, width +
  // outer] (libfranka's rule). The width comes from the observed cloud,
  // which sees part of the object and so tends to be narrower than the
  // object: the outer tolerance is the wider one.
  double grasp_epsilon_inner = 0.01, grasp_epsilon_outer = 0.03;  // m
  std::string camera;      // "" : the driver's default (external) camera
  // Ask a simulated driver for its depth noise model on every frame (seeded
  // per frame from noise_seed); a real driver's depth is noisy anyway.
  bool sim_depth_noise = false;
  uint64_t noise_seed = 0;
  std::string output_dir;  // "" : no report, no pictures
  bool pictures = true;    // a PNG of perception's pixel labels per perception
  perception::PerceptionOptions perception;
  // A trajectory planned from an observation older than this is not
  // executed (planner/plan_age.h; 0: no limit).
  int max_plan_age_ms = 0;
  // A driver lost mid-episode: wait for it, go on only if the arm is where
  // it was (planner/driver_recovery.h).
  DriverRecoveryOptions driver_recovery;
  // SIMULATION ONLY, the given-grasps protocol (planner/given_grasps.h):
  // objects from the simulator's masks with grasps on their true meshes;
  // null (the default): perception only. Must outlive the episode.
  GivenGrasps* given_grasps = nullptr;
  // Looks (the policy's kLook): the wrist camera's views fused with the
  // external view the target was selected from, over the box the command
  // names (its box_B is set per look), and the target out of the fusion.
  perception::TsdfOptions fusion;
  perception::FusedTargetOptions fused_target;
};

class Episode {
 public:
  Episode(client::RobotDriver* driver, planning::RearrangementPolicy* policy,
          const EpisodeOptions& options, const std::atomic<bool>* stop);
  // Runs to the end; the report is filled either way. The status is the
  // first error (the report's outcome names it too).
  absl::Status Run(EpisodeReport* report);
  // Shows the episode as it runs to `observer` (e.g. the MCAP recorder;
  // nullptr: none). It must outlive Run.
  void SetObserver(EpisodeObserver* observer) { observer_ = observer; }

 private:
  absl::Status Loop(EpisodeReport* report);
  // After a lost driver: OK to go on (the arm is where it was, the policy
  // in reach), else the error that ends the episode.
  absl::Status Recover(const absl::Status& lost, EpisodeReport* report);
  absl::Status Perceive(planning::Perception* perception, EpisodeReport* report);
  absl::Status Execute(const planning::PolicyCommand& command, EpisodeReport* report);
  // A kLook: captures the wrist camera, fuses it (a new box: a new volume
  // that starts from the last external view), and keeps the fused target
  // for the next observation. A frame the checks refuse ends the episode;
  // fusion that finds no target only leaves none.
  absl::Status Look(const planning::PolicyCommand& command, EpisodeReport* report);
  // A picture of the call's decision (grasp candidates, the chosen grasp,
  // MPPI rollouts) over the last perception picture, on the first call of
  // each state.
  void DrawDecision(int call, const planning::PolicyCommand& command, const panda::JointVector& q);

  client::RobotDriver* driver_;
  planning::RearrangementPolicy* policy_;
  EpisodeOptions options_;
  const std::atomic<bool>* stop_;
  // driver_ points here: every driver answer passes the restart check.
  TrackedDriver tracked_;
  PlanAgeGuard plan_age_;
  std::chrono::steady_clock::time_point start_;
  EpisodeObserver* observer_ = nullptr;
  client::RobotInfo robot_info_;  // the joint limits the driver's states are checked against
  client::RobotCameraInfo camera_;
  CameraIntrinsics intrinsics_;
  panda::LinkCollisionModel links_;
  uint64_t completed_id_ = 0;
  // Looks: the wrist camera (when the driver has one), the last external
  // frame and table, the volume being fused and its box, the fused target
  // and the look command that made it.
  std::optional<client::RobotCameraInfo> wrist_;
  perception::DepthFrame last_frame_;
  perception::Plane last_table_B_;
  std::optional<perception::TsdfVolume> volume_;
  Aabb volume_box_B_;
  std::optional<planning::ObservedObject> looked_;
  std::vector<float> looked_scene_B_;  // the fused points beside the looked-at target
  uint64_t looked_id_ = 0;
  int looks_ = 0;
  std::optional<bool> grasp_verdict_;
  // Pictures: the last perception's label picture and camera pose, the
  // gripper's surface for drawing grasps, the transitions already drawn.
  RgbImage last_labels_;
  Pose last_X_BC_ = Pose::Identity();
  PointCloud gripper_H_;
  size_t drawn_transitions_ = 0;
};

}  // namespace scn::planner
