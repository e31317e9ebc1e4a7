// scn_planner's configuration: every field is a command-line flag and an
// environment variable (SCN_ + the flag's name in capitals, dashes as
// underscores: --rollouts is SCN_ROLLOUTS; core/common/env_flags.h), as
// server/config.h does for the server. A flag on the command line wins over
// the environment. FinalizePlannerConfig turns the flags into the options
// the episode and the policy take, once.
//
// Frames: B the robot base. The table and the checker's scene volume are
// placed from the robot driver's base pose (ApplyRobotBase), not from flags.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/geometry/types.h"
#include "core/planning/rearrangement_policy.h"
#include "planner/episode.h"
#include "planner/given_grasps.h"

namespace CLI {
class App;
}

namespace scn::planner {

struct PlannerConfig {
  // Connections.
  std::string service = "localhost:50051";  // collision service (or its balancer) host:port
  // Every replica's host:port: a client-side consistent-hash ring on
  // route_key instead of one target (client/replicated_client.h).
  std::vector<std::string> service_replicas;
  std::string route_key;  // x-scn-route-key on every service call
  std::string driver = "localhost:50061";
  std::string checker;  // the service's checker; empty: the server's default
  int deadline_ms = 10000;  // every RPC
  int service_attempts = 8;  // per service call on UNAVAILABLE, within the deadline

  // The policy; its thresholds are overrides resolved against the checker's
  // (planning::ResolveThresholds).
  planning::PolicyOptions policy;
  bool weighted_mppi = false;
  bool reach_ignores_target = false;
  bool grasp_no_approach_sweep = false;
  bool grasp_no_pad_contacts = false;  // --no-grasp-pad-contacts
  // --grasp-arm-gripper-links: "arm", "gripper" or "ignored"
  // (planning::GripperLinksInArmCheck).
  std::string grasp_arm_gripper_links = "arm";
  std::string grasp_arm_gripper_links_with_looks = "arm";  // the same, with --views N
  std::string look_when = "always";  // --look-when
  int targets = 0;  // objects to move; 0: all observed
  // "xmin xmax ymin ymax" in B (m); empty: the table less the edge margin.
  std::string zone_B;
  // "x y z": the checker's scene volume centre in B (m); empty: the table
  // top's centre.
  std::string volume_center_B;

  planner::EpisodeOptions episode;
  // The benchmark protocol: "perception" (the default: grasps sampled on
  // the perceived cloud) or, SIMULATION ONLY, "given-grasps"
  // (planner/given_grasps.h: the simulator's masks and grasps on the true
  // meshes, every collision check still the checker's).
  std::string protocol = kProtocolPerception;
  GivenGraspsOptions given_grasps;  // opening, pre-grasp and seed set by FinalizePlannerConfig
  uint64_t seed = 0;  // every sampler and the simulated depth noise
  // Every collision question into this directory (core/planning/
  // recording_scorer.h; empty: none), at most this many poses and
  // configurations recorded per call.
  std::string record_queries;
  int record_max_poses = 512;
  int record_max_configurations = 64;
  // The episode as an MCAP file (planner/recorder.h; empty: none).
  std::string record;
  std::string log_level = "info";

  // Set by FinalizePlannerConfig from volume_center_B.
  std::optional<Vec3> volume_center_override_B;
};

// Adds every flag (with its environment variable) to `app`, writing into
// `config`. Renamed flags keep their old spelling as an alias for a release
// (docs/flags.md).
void AddPlannerFlags(CLI::App* app, PlannerConfig* config);

// After parsing: the zone and volume parsed, seeds and the MPPI variant set,
// the negated flags applied. InvalidArgument naming the first bad setting.
absl::Status FinalizePlannerConfig(PlannerConfig* config);

// Places the table and the checker's scene volume from the driver's base
// pose X_WB (RobotInfo): the workcell layout's table (W is the table frame)
// seen from that base. Returns the scene volume's pose X_BM. The placement
// zone is an axis-aligned box in B, so the table's sizes are taken along
// B's axes as they are along W's: right for a base facing along the
// table's x axis (yaw 0 or pi, every layout here); a cell mounted at
// another yaw sets --zone.
Pose ApplyRobotBase(const Pose& X_WB, PlannerConfig* config);

}  // namespace scn::planner
