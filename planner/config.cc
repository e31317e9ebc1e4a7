#include "planner/config.h"

#include <sstream>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "core/common/env_flags.h"
#include "core/world/workcell_layout.h"

namespace scn::planner {
namespace {

// "a b c ..." -> n doubles, or false.
bool ParseDoubles(const std::string& text, int n, double* out) {
  std::istringstream in(text);
  for (int i = 0; i < n; ++i)
    if (!(in >> out[i])) return false;
  std::string rest;
  return !(in >> rest);
}

void AddConnectionFlags(CLI::App* app, PlannerConfig* c) {
  EnvOption(app, "--service", c->service, "collision service (or its balancer) HOST:PORT");
  app->add_option("--service-replicas", c->service_replicas,
                  "every collision service replica HOST:PORT (comma separated): a client-side "
                  "consistent-hash ring on --route-key instead of --service")
      ->envname("SCN_SERVICE_REPLICAS")
      ->delimiter(',');
  EnvOption(app, "--route-key", c->route_key,
            "x-scn-route-key on every service call: behind a balancer that hashes on it "
            "(deploy/), or on the client ring, one planner's scene and queries stay on one "
            "replica");
  EnvOption(app, "--driver", c->driver, "robot driver HOST:PORT");
  EnvOption(app, "--checker", c->checker, "the service's checker (default: the server's default)");
  EnvOption(app, "--deadline-ms,--rpc-deadline-ms", c->deadline_ms, "deadline of every RPC (ms)");
  EnvOption(app, "--max-plan-age-ms", c->episode.max_plan_age_ms,
            "do not execute a trajectory planned from an observation older than this (ms; a "
            "late plan is planned again, 3 in a row end the episode; 0: no limit)")
      ->check(CLI::NonNegativeNumber);
  app->add_option_function<int>(
         "--driver-reconnect-ms",
         [c](int ms) { c->episode.driver_recovery.wait = std::chrono::milliseconds(ms); },
         "a lost robot driver: wait this long for it to answer again and go on if the arm is "
         "where it was, else end the episode (ms; 0: end the episode at once; default 10000)")
      ->envname("SCN_DRIVER_RECONNECT_MS")
      ->check(CLI::NonNegativeNumber);
  EnvOption(app, "--service-attempts", c->service_attempts,
            "attempts per service call on UNAVAILABLE (backoff 50 ms doubling to 2 s, within the "
            "deadline): enough to ride out a service restart");
}

void AddThresholdFlags(CLI::App* app, PlannerConfig* c) {
  planning::ThresholdOverrides& t = c->policy.thresholds;
  EnvOption(app, "--threshold", t.all,
            "probability above which the checker's answers collide, for every check: object and "
            "gripper poses and robot configurations (0: the model's planner operating point when "
            "it carries one, else the checker's threshold; --robot-threshold, "
            "--grasp-gripper-threshold and --mppi-threshold override theirs)")
      ->check(CLI::Range(0.0, 0.999));
  EnvOption(app, "--robot-threshold", t.configuration,
            "probability above which a robot configuration (arm, hand, held object) collides in "
            "MPPI and in grasp and placement selection's arm checks; object and gripper poses "
            "keep --threshold's (0: --threshold's; the method's reference policy uses 0.4 for "
            "robot links; --mppi-threshold overrides MPPI's)")
      ->check(CLI::Range(0.0, 0.999));
  EnvOption(app, "--grasp-gripper-threshold", t.gripper_pose,
            "grasp selection: threshold of the gripper-pose check (0: --threshold's)")
      ->check(CLI::Range(0.0, 0.999));
  EnvOption(app, "--mppi-threshold", t.mppi,
            "MPPI: probability above which a check collides (0: --robot-threshold's)")
      ->check(CLI::Range(0.0, 0.999));
}

void AddMppiFlags(CLI::App* app, PlannerConfig* c) {
  planning::MppiOptions& m = c->policy.mppi;
  EnvOption(app, "--rollouts", m.rollouts, "MPPI rollouts T");
  EnvOption(app, "--horizon", m.horizon, "MPPI horizon H");
  EnvOption(app, "--step", m.step, "MPPI step (rad)");
  // --noise is depth noise in every other tool: the MPPI one is named so.
  EnvOption(app, "--mppi-noise,--noise", m.noise,
            "MPPI direction noise (--noise: the old spelling, kept for a release)");
  EnvOption(app, "--checks-per-segment", m.checks_per_segment, "MPPI checks per segment");
  EnvFlag(app, "--weighted", c->weighted_mppi,
          "weighted MPPI (Williams et al.) instead of best-of-N");
  EnvOption(app, "--max-no-progress", c->policy.max_no_progress,
            "MPPI calls without progress before giving up");
  EnvFlag(app, "--table-plane-check,!--no-table-plane-check", c->policy.table_plane_check,
          "test every arm configuration and trajectory check against the perceived table plane "
          "too: a link below the table top collides, whatever the checker answers (default: on)");
  EnvFlag(app, "--reach-ignores-target", c->reach_ignores_target,
          "MPPI's reach leaves the target out of its scene, as the reference does (default: it "
          "avoids the target's observed and inferred points)");
}

void AddGraspFlags(CLI::App* app, PlannerConfig* c) {
  planning::GraspSelectionOptions& g = c->policy.grasp;
  EnvOption(app, "--friction-cone-deg", g.sampler.friction_cone_deg,
            "grasp sampler: friction cone half-angle about the observed normals");
  EnvOption(app, "--grasp-min-contact-height", g.sampler.min_contact_height,
            "grasp sampler: contacts lower than this (m) above the table's clearance are not "
            "tried (default: the pads' reach past the TCP)")
      ->check(CLI::Range(0.0, 0.05));
  EnvFlag(app, "--grasp-downward-first", g.sampler.downward_first,
          "grasp sampler: the approaches about each closing axis start at the most downward one "
          "(straight down for a level axis) instead of a random angle");
  EnvOption(app, "--grasp-inferred-weight", g.inferred_contact_weight,
            "grasp ranking: penalty for a contact on the inferred (unseen) side");
  EnvFlag(app, "--grasp-check-with-table", c->policy.gripper_check_with_table,
          "grasp selection: score the gripper against the scene with the table's points "
          "(default: without, the table tested as a plane)");
  EnvFlag(app, "--grasp-check-with-target", c->policy.gripper_check_with_target,
          "grasp selection: score the gripper poses with the target's measured points in the "
          "scene (for a checker trained on grippers around objects)");
  EnvFlag(app, "--grasp-pad-contacts", g.sampler.predict_pad_contacts,
          "grasp sampler: judge a grasp by where the pads will first touch the cloud when "
          "closing (default: with --views, else by its sampled contact pair)");
  EnvFlag(app, "--no-grasp-pad-contacts", c->grasp_no_pad_contacts,
          "grasp sampler: judge grasps by their sampled contact pair even with --views");
  EnvFlag(app, "--grasp-no-approach-sweep", c->grasp_no_approach_sweep,
          "grasp sampler: keep the target's points out of the gripper at the grasp only "
          "(default: all along the approach from the pre-grasp)");
  EnvOption(app, "--grasp-touch-tolerance", g.sampler.touch_tolerance,
            "grasp sampler: points within this much (m) of a pad's first touch must face it "
            "within the cone too");
  EnvOption(app, "--grasp-measured-clearance", g.sampler.measured_side_clearance,
            "grasp sampler: with an inferred far contact, shift the hand toward it until the "
            "measured contact's pad clears it by this much (m; 0: centred on the contacts)");
  EnvOption(app, "--grasp-arm-gripper-links", c->grasp_arm_gripper_links,
            "grasp selection: how the arm check at the grasp and pre-grasp judges the hand and "
            "fingers, which step 1 just checked as the gripper at the same poses: arm (with the "
            "arm, at the configuration threshold), gripper (at the gripper-pose threshold), "
            "ignored")
      ->check(CLI::IsMember({"arm", "gripper", "ignored"}));
  EnvOption(app, "--grasp-arm-gripper-links-with-looks", c->grasp_arm_gripper_links_with_looks,
            "the same for a target the wrist has looked at (--views N): its grasps close on "
            "measured faces")
      ->check(CLI::IsMember({"arm", "gripper", "ignored"}));
  EnvOption(app, "--grasp-approach-checks", g.approach_checks,
            "grasp selection: gripper poses checked between the pre-grasp and the grasp");
  EnvOption(app, "--grasp-probability-weight", g.probability_weight,
            "grasp selection: weight of the checks' probability in the grasp ranking (0: the "
            "grasp's shape and reach alone, the checks only filtering)")
      ->check(CLI::NonNegativeNumber);
  EnvOption(app, "--grasp-approach-threshold", g.approach_threshold,
            "grasp selection: threshold of the pre-grasp and approach gripper poses (the grasp "
            "pose keeps the gripper threshold; 0: the gripper threshold for all)")
      ->check(CLI::Range(0.0, 0.999));
  EnvOption(app, "--grasp-gripper-pad", g.gripper_pad,
            "grasp selection: clearance (m) the gripper-pose check asks of the scene (the scored "
            "gripper cloud grown by it)")
      ->check(CLI::Range(0.0, 0.05));
  EnvOption(app, "--grasp-max-ik", g.max_ik,
            "grasp selection: gripper-free candidates given to IK, best first");
  EnvFlag(app, "--grasp-ik-until-pairs", g.ik_until_pairs,
          "grasp selection: IK down the ranking until --grasp-max-ik pairs are found (at most "
          "--grasp-max-ik-tries candidates, 0: all) instead of the best --grasp-max-ik only");
  EnvOption(app, "--grasp-max-ik-tries", g.max_ik_tries,
            "grasp selection: with --grasp-ik-until-pairs, candidates given to IK at most (0: all)")
      ->check(CLI::NonNegativeNumber);
  EnvFlag(app, "--grasp-closing-clear-of-scene,!--no-grasp-closing-clear-of-scene",
          g.sampler.closing_clear_of_scene,
          "grasp sampler: drop a candidate whose closing fingers would meet a perceived scene "
          "point (a neighbour) before the target (default: on)");
  EnvOption(
      app, "--grasp-ik-batches", g.ik_batches,
      "grasp selection: batches of --grasp-max-ik candidates tried down the ranking, the next "
      "only when no plan of the ones before passed the arm check (1: the best batch alone)")
      ->check(CLI::PositiveNumber);
  EnvOption(app, "--grasp-ik-restarts", g.ik.max_restarts,
            "grasp selection: IK restarts per pose after the seeded attempt");
  EnvOption(app, "--grasp-max-joint-delta", g.max_joint_delta,
            "grasp selection: largest joint change from pre-grasp to grasp (rad)");
  EnvOption(app, "--grasp-epsilon-inner", c->episode.grasp_epsilon_inner,
            "grasp holds down to width - this (m)");
  EnvOption(app, "--grasp-epsilon-outer", c->episode.grasp_epsilon_outer,
            "grasp holds up to width + this (m)");
}

void AddProtocolFlags(CLI::App* app, PlannerConfig* c) {
  EnvOption(app, "--protocol", c->protocol,
            "benchmark protocol: perception (the default: perception segments the objects and "
            "grasps are sampled on their clouds) or given-grasps (SIMULATION ONLY, the paper's "
            "simulation protocol: the simulated driver's masks and antipodal grasps on the "
            "target's true mesh; the checker still checks every grasp, pre-grasp, reach and "
            "placement)")
      ->check(CLI::IsMember({kProtocolPerception, kProtocolGivenGrasps}));
  EnvOption(app, "--given-grasps-per-object", c->given_grasps.grasps_per_object,
            "given-grasps protocol: grasps asked per object of the simulator")
      ->check(CLI::Range(1, 1000));
}

void AddEpisodeFlags(CLI::App* app, PlannerConfig* c) {
  EnvOption(app, "--targets", c->targets, "objects to move (0: all)");
  EnvOption(app, "--views", c->policy.views,
            "wrist-camera looks at each target before its grasps, fused with the external view "
            "(0: none; docs/planning.md)")
      ->check(CLI::Range(0, 8));
  EnvOption(app, "--placed-share", c->policy.placed_share,
            "a perceived object with this share of its points on a placed object's cloud where "
            "it was put is that object, not a new one (0: the centroid test alone)")
      ->check(CLI::Range(0.0, 1.0));
  EnvFlag(app, "--placed-claims-nearest,!--no-placed-claims-nearest",
          c->policy.placed_claims_nearest,
          "each placed object is the perceived object nearest where it was put, when within "
          "its own extent (default: off; only within 5 cm)");
  EnvOption(app, "--placement-clearance", c->policy.placement.clearance_m,
            "placements that keep the held object this far (m, x-y) from every perceived scene "
            "point are tried first (0: the lowest first, wherever)")
      ->check(CLI::Range(0.0, 0.5));
  EnvOption(app, "--place-lower-to", c->policy.place_lower_to_m,
            "after a placement clear of the scene is reached, move the hand straight down until "
            "the held object is this far (m) above the height it rested at, then open (0: open "
            "where the placement was reached)")
      ->check(CLI::Range(0.0, 0.5));
  EnvOption(app, "--retry-left", c->policy.retry_left,
            "take an object left unmoved (no grasp found, grasps missed, no progress) again up "
            "to N times, once no untried object is left and another has been placed since "
            "(default 1; 0: never)")
      ->check(CLI::Range(0, 10));
  EnvFlag(app, "--placed-match-xy", c->policy.placed_match_xy,
          "an object seen within the match distance of a place done in x-y, and below it, is "
          "that object (a released object falls straight down; default: the 3-D distance)");
  EnvFlag(app, "--retry-left-when-idle", c->policy.retry_left_when_idle,
          "with --retry-left: once nothing else is left to take, take an object left unmoved "
          "again even if nothing was placed since it was left");
  EnvFlag(app, "--looks-fuse-scene,!--no-looks-fuse-scene", c->policy.scene_from_looks,
          "with --views: the scene the checker gets takes the fused neighbours in the looks' "
          "volume in place of the external view's points there (default: off)");
  EnvFlag(app, "--clear-view,!--no-clear-view", c->policy.clear_view_before_done,
          "before ending the episode for want of objects, move the arm back to its starting "
          "configuration, out of the camera's view, and perceive again (default; "
          "--no-clear-view ends it wherever the arm stands)");
  EnvOption(app, "--look-when", c->look_when,
            "with --views: always (before each target's first grasp selection), no-grasp (only "
            "once the external view gave the target no grasp), no-grasp-or-miss (then, and after "
            "a missed grasp)")
      ->check(CLI::IsMember({"always", "no-grasp", "no-grasp-or-miss"}));
  EnvOption(app, "--zone", c->zone_B,
            "placement zone in the base frame: 'xmin xmax ymin ymax' (m; default: the table less "
            "its edge margin)");
  EnvOption(app, "--volume", c->volume_center_B,
            "the checker's scene volume centre in the base frame 'x y z' (default: the table "
            "centre, from the driver's base pose)");
  EnvOption(app, "--seed", c->seed, "seed of every sampler");
  EnvOption(app, "--record-queries", c->record_queries,
            "record every collision question and its answer into DIR (questions.scnq, "
            "docs/dataset_format.md), for labelling by ground truth");
  EnvOption(app, "--record-max-poses", c->record_max_poses,
            "recorded object poses per scoring call, drawn by --seed")
      ->check(CLI::PositiveNumber);
  EnvOption(app, "--record-max-configs", c->record_max_configurations,
            "recorded configurations per scoring call (an MPPI call asks thousands)")
      ->check(CLI::PositiveNumber);
  EnvOption(app, "--record", c->record,
            "record the episode into FILE.mcap (Foxglove schemas: clouds, transforms, grasps, "
            "rollouts, contacts, transitions; planner/recorder.h), for Foxglove or scn view");
  EnvOption(app, "--out,--output", c->episode.output_dir,
            "folder for report.json and pictures (--output: the old spelling)");
  EnvFlag(app, "--pictures,!--no-pictures", c->episode.pictures,
          "PNG of perception per perception");
  EnvOption(app, "--camera", c->episode.camera, "driver camera ('' external, 'wrist')");
  EnvOption(app, "--normal-radius", c->episode.perception.target.normals.radius_m,
            "perception: the neighbourhood radius (m) of the objects' surface normals, which the "
            "grasp sampler's friction cone tests")
      ->check(CLI::Range(0.003, 0.05));
  EnvOption(app, "--normal-refine", c->episode.perception.target.normals.refine_passes,
            "perception: edge-aware refinement passes of the objects' normals (0: off; each "
            "refits a normal over the neighbours whose normals agree with it)")
      ->check(CLI::Range(0, 10));
  EnvFlag(app, "--mirror-completion", c->episode.perception.mirror_completion,
          "perception: each object's hidden side as its seen side turned half way about a "
          "vertical axis that the depth image places (core/perception/mirror_completion.h); "
          "the hull completion where no axis passes");
  EnvFlag(app, "--mirror-fill-walls,!--no-mirror-fill-walls",
          c->episode.perception.mirror.fill_walls,
          "with --mirror-completion: the hull's walls fill what the half turn leaves open "
          "(--no-mirror-fill-walls: its bottom only)");
  EnvFlag(app, "--sim-depth-noise", c->episode.sim_depth_noise,
          "ask a simulated driver for noisy depth (its noise model, seeded by --seed)");
  EnvOption(app, "--time-limit", c->episode.time_limit_s, "episode time limit (s)");
  EnvOption(app, "--max-policy-calls", c->episode.max_policy_calls, "policy call limit");
  EnvOption(app, "--velocity-scale", c->episode.velocity_scale, "trajectory velocity scale");
  EnvOption(app, "--log-level", c->log_level, "trace, debug, info, warn, error");
}

}  // namespace

void AddPlannerFlags(CLI::App* app, PlannerConfig* config) {
  AddConnectionFlags(app, config);
  AddThresholdFlags(app, config);
  AddMppiFlags(app, config);
  AddGraspFlags(app, config);
  AddEpisodeFlags(app, config);
  AddProtocolFlags(app, config);
}

absl::Status FinalizePlannerConfig(PlannerConfig* c) {
  planning::PolicyOptions& p = c->policy;
  p.reach_avoids_target = !c->reach_ignores_target;
  p.grasp.sampler.sweep_target = !c->grasp_no_approach_sweep;
  if (c->grasp_no_pad_contacts) {
    if (p.grasp.sampler.predict_pad_contacts)
      return absl::InvalidArgumentError("--grasp-pad-contacts and --no-grasp-pad-contacts together");
    p.pad_contacts_with_looks = false;
  }
  auto links = [](const std::string& name) {
    return name == "gripper"   ? planning::GripperLinksInArmCheck::kGripperThreshold
           : name == "ignored" ? planning::GripperLinksInArmCheck::kIgnored
                               : planning::GripperLinksInArmCheck::kArmThreshold;
  };
  p.grasp.gripper_links = links(c->grasp_arm_gripper_links);
  p.gripper_links_with_looks = links(c->grasp_arm_gripper_links_with_looks);
  using LookWhen = planning::PolicyOptions::LookWhen;
  p.look_when = c->look_when == "no-grasp"           ? LookWhen::kNoGrasp
                : c->look_when == "no-grasp-or-miss" ? LookWhen::kNoGraspOrMiss
                                                     : LookWhen::kAlways;
  p.mppi.method = c->weighted_mppi ? planning::MppiMethod::kWeighted : planning::MppiMethod::kBestOfN;
  p.mppi.seed = c->seed;
  p.seed = c->seed;
  p.max_objects = c->targets;
  c->episode.noise_seed = c->seed;
  if (c->protocol != kProtocolPerception && c->protocol != kProtocolGivenGrasps) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--protocol: '", c->protocol, "' (perception, or given-grasps in simulation only)"));
  }
  p.given_grasps = c->protocol == kProtocolGivenGrasps;
  c->given_grasps.opening = p.grasp.sampler.opening;
  c->given_grasps.pregrasp_offset = p.grasp.sampler.pregrasp_offset;
  c->given_grasps.seed = c->seed;
  if (!c->zone_B.empty()) {
    double z[4];
    if (!ParseDoubles(c->zone_B, 4, z)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--zone wants 'xmin xmax ymin ymax', got '", c->zone_B, "'"));
    }
    p.placement.zone_x_min = z[0];
    p.placement.zone_x_max = z[1];
    p.placement.zone_y_min = z[2];
    p.placement.zone_y_max = z[3];
  }
  c->volume_center_override_B.reset();
  if (!c->volume_center_B.empty()) {
    double v[3];
    if (!ParseDoubles(c->volume_center_B, 3, v)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--volume wants 'x y z', got '", c->volume_center_B, "'"));
    }
    c->volume_center_override_B = Vec3(v[0], v[1], v[2]);
  }
  if (c->deadline_ms <= 0) return absl::InvalidArgumentError("--deadline-ms must be positive");
  if (c->service_attempts < 1) return absl::InvalidArgumentError("--service-attempts must be >= 1");
  return absl::OkStatus();
}

Pose ApplyRobotBase(const Pose& X_WB, PlannerConfig* c) {
  WorkcellLayout layout = DefaultWorkcellLayout();
  layout.X_WB = X_WB;
  planning::Table& table = c->policy.placement.table;
  table.center_B = layout.TableCenter_B();
  table.size_x = layout.table.size_x_m;
  table.size_y = layout.table.size_y_m;
  if (c->volume_center_override_B) return Pose(Eigen::Translation3d(*c->volume_center_override_B));
  return layout.X_BM();
}

}  // namespace scn::planner
