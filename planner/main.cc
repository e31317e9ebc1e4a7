// scn_planner: rearranges the objects on a table with a Franka Panda. It
// talks to a robot driver (scn.robot.v1: joint state, depth, trajectories,
// gripper) and to the collision service (scn.collision.v1, through
// ServiceScorer), and runs core/perception and core/planning's
// RearrangementPolicy between them (planner/episode.h). SIGINT or SIGTERM
// stops the arm and ends the episode; the report is written either way.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "client/collision_client.h"
#include "client/robot_driver_client.h"
#include "client/service_scorer.h"
#include "planner/episode.h"
#include "spdlog/spdlog.h"

namespace {

std::atomic<bool> g_stop{false};

// "a b c ..." -> n doubles, or false.
bool ParseDoubles(const std::string& text, int n, double* out) {
  std::istringstream in(text);
  for (int i = 0; i < n; ++i)
    if (!(in >> out[i])) return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace scn;
  CLI::App app{"scn_planner: tabletop rearrangement over a robot driver and the collision service"};
  std::string service = "localhost:50051", driver_target = "localhost:50061", checker;
  std::string zone, volume, log_level = "info";
  double table_center_x = 0.62;
  int rpc_deadline_ms = 10000, targets = 0, service_attempts = 8;
  uint64_t seed = 0;
  bool weighted = false;
  bool reach_ignores_target = false, grasp_no_approach_sweep = false;
  planning::PolicyOptions policy_options;
  planner::EpisodeOptions episode_options;
  planning::MppiOptions& mppi = policy_options.mppi;
  app.add_option("--service", service, "collision service HOST:PORT")->capture_default_str();
  app.add_option("--driver", driver_target, "robot driver HOST:PORT")->capture_default_str();
  app.add_option("--checker", checker, "the service's checker (default: the server's default)");
  app.add_option("--targets", targets, "objects to move (0: all)")->capture_default_str();
  app.add_option("--zone", zone, "placement zone in the base frame: 'xmin xmax ymin ymax' (m)");
  app.add_option("--table-center-x", table_center_x, "table centre along base x (m)")
      ->capture_default_str();
  app.add_option("--volume", volume,
                 "the checker's scene volume centre in the base frame 'x y z' (default: the "
                 "table centre)");
  app.add_option("--rollouts", mppi.rollouts, "MPPI rollouts T")->capture_default_str();
  app.add_option("--horizon", mppi.horizon, "MPPI horizon H")->capture_default_str();
  app.add_option("--step", mppi.step, "MPPI step (rad)")->capture_default_str();
  app.add_option("--noise", mppi.noise, "MPPI direction noise")->capture_default_str();
  app.add_option("--checks-per-segment", mppi.checks_per_segment, "MPPI checks per segment")
      ->capture_default_str();
  app.add_option("--mppi-threshold", mppi.collision_threshold,
                 "MPPI: probability above which a check collides (0: --threshold's, as grasp "
                 "and placement selection)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  double threshold = 0;
  app.add_option("--threshold", threshold,
                 "probability above which the checker's answers collide, for every check: "
                 "object and gripper poses and robot configurations (0: the model's planner "
                 "operating point when it carries one, else the checker's threshold; "
                 "--robot-threshold, --grasp-gripper-threshold and --mppi-threshold override "
                 "theirs)")
      ->check(CLI::Range(0.0, 0.999))
      ->capture_default_str();
  double robot_threshold = 0;
  app.add_option("--robot-threshold", robot_threshold,
                 "probability above which a robot configuration (arm, hand, held object) "
                 "collides in MPPI and in grasp and placement selection's arm checks; object "
                 "and gripper poses keep --threshold's (0: --threshold's; the method's "
                 "reference policy uses 0.4 for robot links; --mppi-threshold overrides MPPI's)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_flag("--weighted", weighted, "weighted MPPI (Williams et al.) instead of best-of-N");
  app.add_option("--max-no-progress", policy_options.max_no_progress,
                 "MPPI calls without progress before giving up")
      ->capture_default_str();
  app.add_option("--friction-cone-deg", policy_options.grasp.sampler.friction_cone_deg,
                 "grasp sampler: friction cone half-angle about the observed normals")
      ->capture_default_str();
  app.add_option("--grasp-inferred-weight", policy_options.grasp.inferred_contact_weight,
                 "grasp ranking: penalty for a contact on the inferred (unseen) side")
      ->capture_default_str();
  app.add_flag("--grasp-check-with-table", policy_options.gripper_check_with_table,
               "grasp selection: score the gripper against the scene with the table's points "
               "(default: without, the table tested as a plane)");
  app.add_flag("--grasp-check-with-target", policy_options.gripper_check_with_target,
               "grasp selection: score the gripper poses with the target's measured points in "
               "the scene (for a checker trained on grippers around objects)");
  app.add_flag("--reach-ignores-target", reach_ignores_target,
               "MPPI's reach leaves the target out of its scene, as the reference does "
               "(default: it avoids the target's observed and inferred points)");
  app.add_flag("--grasp-pad-contacts", policy_options.grasp.sampler.predict_pad_contacts,
               "grasp sampler: judge a grasp by where the pads will first touch the cloud when "
               "closing (default: by its sampled contact pair)");
  app.add_flag("--grasp-no-approach-sweep", grasp_no_approach_sweep,
               "grasp sampler: keep the target's points out of the gripper at the grasp only "
               "(default: all along the approach from the pre-grasp)");
  app.add_option("--grasp-touch-tolerance", policy_options.grasp.sampler.touch_tolerance,
                 "grasp sampler: points within this much (m) of a pad's first touch must face "
                 "it within the cone too")
      ->capture_default_str();
  app.add_option("--grasp-measured-clearance", policy_options.grasp.sampler.measured_side_clearance,
                 "grasp sampler: with an inferred far contact, shift the hand toward it until the "
                 "measured contact's pad clears it by this much (m; 0: centred on the contacts)")
      ->capture_default_str();
  app.add_option("--grasp-approach-checks", policy_options.grasp.approach_checks,
                 "grasp selection: gripper poses checked between the pre-grasp and the grasp")
      ->capture_default_str();
  app.add_option("--grasp-gripper-pad", policy_options.grasp.gripper_pad,
                 "grasp selection: clearance (m) the gripper-pose check asks of the scene (the "
                 "scored gripper cloud grown by it)")
      ->check(CLI::Range(0.0, 0.05))
      ->capture_default_str();
  app.add_option("--grasp-gripper-threshold", policy_options.grasp.gripper_threshold,
                 "grasp selection: threshold of the gripper-pose check (0: --threshold's)")
      ->capture_default_str();
  app.add_option("--grasp-max-ik", policy_options.grasp.max_ik,
                 "grasp selection: gripper-free candidates given to IK, best first")
      ->capture_default_str();
  app.add_option("--grasp-ik-restarts", policy_options.grasp.ik.max_restarts,
                 "grasp selection: IK restarts per pose after the seeded attempt")
      ->capture_default_str();
  app.add_option("--grasp-max-joint-delta", policy_options.grasp.max_joint_delta,
                 "grasp selection: largest joint change from pre-grasp to grasp (rad)")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of every sampler")->capture_default_str();
  app.add_option("--output", episode_options.output_dir, "folder for report.json and pictures");
  app.add_flag("--pictures,!--no-pictures", episode_options.pictures, "PNG of perception per perception")
      ->capture_default_str();
  app.add_option("--grasp-epsilon-inner", episode_options.grasp_epsilon_inner,
                 "grasp holds down to width - this (m)")
      ->capture_default_str();
  app.add_option("--grasp-epsilon-outer", episode_options.grasp_epsilon_outer,
                 "grasp holds up to width + this (m)")
      ->capture_default_str();
  app.add_option("--camera", episode_options.camera, "driver camera ('' external, 'wrist')");
  app.add_flag("--sim-depth-noise", episode_options.sim_depth_noise,
               "ask a simulated driver for noisy depth (its noise model, seeded by --seed)");
  app.add_option("--time-limit", episode_options.time_limit_s, "episode time limit (s)")->capture_default_str();
  app.add_option("--max-policy-calls", episode_options.max_policy_calls, "policy call limit")->capture_default_str();
  app.add_option("--velocity-scale", episode_options.velocity_scale, "trajectory velocity scale")
      ->capture_default_str();
  app.add_option("--rpc-deadline-ms", rpc_deadline_ms, "deadline of every RPC (ms)")
      ->capture_default_str();
  app.add_option("--service-attempts", service_attempts,
                 "attempts per service call on UNAVAILABLE (backoff 50 ms doubling to 2 s, "
                 "within the deadline): enough to ride out a service restart")
      ->capture_default_str();
  std::string route_key;
  app.add_option("--route-key", route_key,
                 "x-scn-route-key on every service call: behind a balancer that hashes on it "
                 "(deploy/), one planner's scene and queries stay on one replica")
      ->envname("SCN_ROUTE_KEY");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  policy_options.reach_avoids_target = !reach_ignores_target;
  policy_options.grasp.configuration_threshold = robot_threshold;
  policy_options.placement.configuration_threshold = robot_threshold;
  if (mppi.collision_threshold == 0) mppi.collision_threshold = robot_threshold;
  policy_options.grasp.sampler.sweep_target = !grasp_no_approach_sweep;
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  mppi.method = weighted ? planning::MppiMethod::kWeighted : planning::MppiMethod::kBestOfN;
  mppi.seed = seed;
  policy_options.seed = seed;
  policy_options.max_objects = targets;
  policy_options.placement.table.center_B.x() = table_center_x;
  if (!zone.empty()) {
    double z[4];
    if (!ParseDoubles(zone, 4, z)) {
      std::fprintf(stderr, "--zone wants 'xmin xmax ymin ymax'\n");
      return 2;
    }
    policy_options.placement.zone_x_min = z[0];
    policy_options.placement.zone_x_max = z[1];
    policy_options.placement.zone_y_min = z[2];
    policy_options.placement.zone_y_max = z[3];
  }
  double v[3] = {table_center_x, 0, 0};
  if (!volume.empty() && !ParseDoubles(volume, 3, v)) {
    std::fprintf(stderr, "--volume wants 'x y z'\n");
    return 2;
  }
  episode_options.noise_seed = seed;
  const std::string& output = episode_options.output_dir;
  if (!output.empty()) std::filesystem::create_directories(output);

  // SIGINT / SIGTERM set a flag (a handler, not sigwait: libraries may have
  // started threads before main that would take a blocked signal's default
  // action); a watcher thread stops the arm when it sees the flag.
  struct sigaction action {};
  action.sa_handler = [](int) { g_stop.store(true); };
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  client::ClientOptions service_options;
  service_options.target = service;
  service_options.deadline = std::chrono::milliseconds(rpc_deadline_ms);
  service_options.connect_timeout = std::chrono::milliseconds(rpc_deadline_ms);
  service_options.max_attempts = service_attempts;
  service_options.route_key = route_key;
  auto collision = client::CollisionClient::Connect(service_options);
  if (!collision.ok()) {
    spdlog::critical("planner: collision service {}: {}", service, collision.status().ToString());
    return 1;
  }
  client::RobotDriverClientOptions driver_options;
  driver_options.target = driver_target;
  driver_options.deadline = std::chrono::milliseconds(rpc_deadline_ms);
  driver_options.connect_timeout = std::chrono::milliseconds(rpc_deadline_ms);
  // One motion may not outlast the episode.
  driver_options.motion_deadline =
      std::chrono::milliseconds(static_cast<int64_t>(1000 * (episode_options.time_limit_s + 30)));
  auto driver = client::RobotDriverClient::Connect(driver_options);
  if (!driver.ok()) {
    spdlog::critical("planner: robot driver {}: {}", driver_target, driver.status().ToString());
    return 1;
  }
  client::ServiceScorerOptions scorer_options;
  scorer_options.checker = checker;
  scorer_options.X_BM = Pose(Eigen::Translation3d(v[0], v[1], v[2]));
  scorer_options.threshold = threshold;
  auto scorer = client::ServiceScorer::Create(collision->get(), scorer_options);
  if (!scorer.ok()) {
    spdlog::critical("planner: {}", scorer.status().ToString());
    return 1;
  }
  auto policy = planning::RearrangementPolicy::Create(scorer->get(), policy_options);
  if (!policy.ok()) {
    spdlog::critical("planner: {}", policy.status().ToString());
    return 1;
  }
  spdlog::info(
      "planner: service {} (checker {}, threshold {} from {}), driver {}, MPPI {} x {} x {}",
      service, (*scorer)->checker(), (*scorer)->threshold(), (*scorer)->threshold_source(),
      driver_target, mppi.rollouts, mppi.horizon, mppi.checks_per_segment);

  client::RobotDriverClient* driver_ptr = driver->get();
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    while (!finished.load()) {
      if (g_stop.load()) {
        spdlog::warn("planner: signal: stopping the arm");
        auto s = driver_ptr->Stop();
        if (!s.ok()) spdlog::error("planner: Stop failed: {}", s.status().ToString());
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  planner::Episode episode(driver_ptr, &*policy, episode_options, &g_stop);
  planner::EpisodeReport report;
  const absl::Status status = episode.Run(&report);
  finished = true;
  watcher.join();
  const client::ServiceScorerStats st = (*scorer)->stats();
  spdlog::info(
      "planner: {} after {:.1f} s: {} objects moved, {} of {} grasps held, {} policy calls, "
      "{} service queries ({} configurations), {} re-uploads",
      report.outcome, report.wall_s, report.objects_moved, report.grasps_succeeded,
      report.grasps_attempted, report.policy_calls.size(), st.queries, st.configurations,
      st.reuploads);
  for (const auto& [state, seconds] : report.state_seconds)
    spdlog::info("planner: {:8s} {:.2f} s", state, seconds);
  if (!output.empty()) {
    const absl::Status w = planner::WriteReport(output + "/report.json", report);
    if (!w.ok()) spdlog::error("planner: {}", w.ToString());
  }
  if (!status.ok()) {
    spdlog::error("planner: {}", status.ToString());
    return 1;
  }
  return 0;
}
