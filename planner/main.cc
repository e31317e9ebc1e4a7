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
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "client/replicated_client.h"
#include "client/robot_driver_client.h"
#include "client/service_scorer.h"
#include "client/sim_control_client.h"
#include "core/planning/recording_scorer.h"
#include "core/planning/timing_scorer.h"
#include "planner/config.h"
#include "planner/episode.h"
#include "planner/recorder.h"
#include "planner/scene_tap.h"
#include "spdlog/spdlog.h"

namespace {

std::atomic<bool> g_stop{false};

}  // namespace

int main(int argc, char** argv) {
  using namespace scn;
  CLI::App app{"scn_planner: tabletop rearrangement over a robot driver and the collision service"};
  planner::PlannerConfig config;
  planner::AddPlannerFlags(&app, &config);
  CLI11_PARSE(app, argc, argv);
  if (const absl::Status s = planner::FinalizePlannerConfig(&config); !s.ok()) {
    std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  const planner::EpisodeOptions& episode_options = config.episode;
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

  // One target (the server, or a balancer hashing x-scn-route-key) or, with
  // --service-replicas, the client's own consistent-hash ring. Either way
  // UNAVAILABLE is retried and a lost scene or object is uploaded again, in
  // the client, once.
  client::ReplicatedClientOptions service_options;
  service_options.client.target = config.service;
  service_options.client.deadline = std::chrono::milliseconds(config.deadline_ms);
  service_options.client.connect_timeout = std::chrono::milliseconds(config.deadline_ms);
  service_options.client.max_attempts = config.service_attempts;
  service_options.client.route_key = config.route_key;
  service_options.replicas = config.service_replicas;
  auto collision = client::ReplicatedClient::Create(service_options);
  if (!collision.ok()) {
    spdlog::critical("planner: collision service {}: {}", config.service,
                     collision.status().ToString());
    return 1;
  }
  client::RobotDriverClientOptions driver_options;
  driver_options.target = config.driver;
  driver_options.deadline = std::chrono::milliseconds(config.deadline_ms);
  driver_options.connect_timeout = std::chrono::milliseconds(config.deadline_ms);
  // One motion may not outlast the episode.
  driver_options.motion_deadline =
      std::chrono::milliseconds(static_cast<int64_t>(1000 * (episode_options.time_limit_s + 30)));
  auto driver = client::RobotDriverClient::Connect(driver_options);
  if (!driver.ok()) {
    spdlog::critical("planner: robot driver {}: {}", config.driver, driver.status().ToString());
    return 1;
  }
  // The base's mounting comes from the driver, so that another cell needs
  // no flag: the table and the checker's volume are placed from it.
  auto robot_info = (*driver)->GetRobotInfo();
  if (!robot_info.ok()) {
    spdlog::critical("planner: robot driver {}: GetRobotInfo: {}", config.driver,
                     robot_info.status().ToString());
    return 1;
  }
  const Pose X_BM = planner::ApplyRobotBase(robot_info->X_WB, &config);
  client::ServiceScorerOptions scorer_options;
  scorer_options.checker = config.checker;
  scorer_options.X_BM = X_BM;
  auto scorer = client::ServiceScorer::Create(collision->get(), scorer_options);
  if (!scorer.ok()) {
    spdlog::critical("planner: {}", scorer.status().ToString());
    return 1;
  }
  // --record: the episode into an MCAP file. Ground truth only from a
  // driver that simulates, on /sim/ channels; the policy never sees it. The
  // scene clouds are tapped on their way to the service.
  std::unique_ptr<planner::EpisodeRecorder> episode_recorder;
  std::unique_ptr<client::SimControlClient> sim_control;
  // The checker's share of the planning time, measured where the planner
  // waits on it (innermost, so the recorders the policy finds stay outside).
  planning::TimingScorer timed(scorer->get());
  planning::ConfigurationScorer* asked = &timed;
  std::unique_ptr<planner::SceneTapScorer> scene_tap;
  if (!config.record.empty()) {
    planner::RecorderOptions record;
    record.path = config.record;
    record.X_WB = robot_info->X_WB;
    record.placement = config.policy.placement;
    if (robot_info->simulated) {
      client::SimControlClientOptions sim;
      sim.target = config.driver;
      sim.deadline = std::chrono::milliseconds(config.deadline_ms);
      auto control = client::SimControlClient::Connect(sim);
      if (control.ok()) {
        sim_control = *std::move(control);
        record.sim_truth = [c = sim_control.get()] { return c->SimGetGroundTruth(); };
      } else {
        spdlog::warn("planner: --record: no ground truth: {}", control.status().ToString());
      }
    }
    auto r = planner::EpisodeRecorder::Create(record, panda::LinkCollisionModel::BuiltIn());
    if (!r.ok()) {
      spdlog::critical("planner: --record: {}", r.status().ToString());
      return 1;
    }
    episode_recorder = *std::move(r);
    scene_tap = std::make_unique<planner::SceneTapScorer>(
        asked, [rec = episode_recorder.get()](const float* cloud_B, int64_t n) {
          rec->OnSceneSent(cloud_B, n);
        });
    asked = scene_tap.get();
  }
  // --record-queries: the policy asks through a recorder that forwards
  // every call unchanged (before the policy exists: it adds the gripper).
  std::unique_ptr<planning::RecordingScorer> recorder;
  if (!config.record_queries.empty()) {
    planning::RecordingOptions record;
    record.dir = config.record_queries;
    record.max_poses_per_call = config.record_max_poses;
    record.max_configurations_per_call = config.record_max_configurations;
    record.seed = config.seed;
    record.X_BM = X_BM;  // so the questions can become dataset pairs (in M)
    auto r = planning::RecordingScorer::Create(asked, record);
    if (!r.ok()) {
      spdlog::critical("planner: --record-queries: {}", r.status().ToString());
      return 1;
    }
    recorder = *std::move(r);
    asked = recorder.get();
  }
  auto policy = planning::RearrangementPolicy::Create(asked, config.policy);
  if (!policy.ok()) {
    spdlog::critical("planner: {}", policy.status().ToString());
    return 1;
  }
  const planning::MppiOptions& mppi = config.policy.mppi;
  spdlog::info(
      "planner: service {} (checker {}, threshold {} from {}; gripper {}, arm {}, MPPI {}), "
      "driver {}, MPPI {} x {} x {}",
      (*collision)->CurrentTarget(), (*scorer)->checker(), policy->thresholds().object_pose,
      policy->thresholds().source, policy->thresholds().gripper_pose,
      policy->thresholds().configuration, policy->thresholds().mppi, config.driver, mppi.rollouts,
      mppi.horizon, mppi.checks_per_segment);

  // --protocol given-grasps (SIMULATION ONLY): the simulated driver's masks
  // and grasps on the true meshes, judged by the same checker.
  std::unique_ptr<planner::GivenGrasps> given_grasps;
  if (config.protocol == planner::kProtocolGivenGrasps) {
    auto given = planner::ConnectGivenGrasps(*robot_info, config.driver,
                                             std::chrono::milliseconds(config.deadline_ms),
                                             config.given_grasps);
    if (!given.ok()) {
      spdlog::critical("planner: {}", given.status().ToString());
      return 1;
    }
    given_grasps = *std::move(given);
    config.episode.given_grasps = given_grasps.get();
    spdlog::warn("planner: protocol given-grasps (SIMULATION ONLY): objects from the simulator's "
                 "masks, grasps from their true meshes");
  }

  client::RobotDriver* driver_ptr = driver->get();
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
  if (episode_recorder) episode.SetObserver(episode_recorder.get());
  planner::EpisodeReport report;
  const absl::Status status = episode.Run(&report);
  finished = true;
  watcher.join();
  const client::ServiceScorerStats st = (*scorer)->stats();
  spdlog::info(
      "planner: {} after {:.1f} s: {} objects moved, {} of {} grasps held, {} policy calls, "
      "{} service queries ({} configurations), {} re-uploads, {} failovers",
      report.outcome, report.wall_s, report.objects_moved, report.grasps_succeeded,
      report.grasps_attempted, report.policy_calls.size(), st.queries, st.configurations,
      st.reuploads, (*collision)->stats().failovers);
  for (const auto& [state, seconds] : report.state_seconds)
    spdlog::info("planner: {:8s} {:.2f} s", state, seconds);
  std::string checker_time;
  for (int c = 0; c < planning::kNumScorerCalls; ++c) {
    const auto call = static_cast<planning::ScorerCall>(c);
    const planning::ScorerCallTotals t = timed.totals(call);
    report.checker_seconds[planning::ScorerCallName(call)] = t.seconds;
    if (t.calls > 0)
      checker_time += fmt::format(", {} {:.2f} s ({} calls)", planning::ScorerCallName(call),
                                  t.seconds, t.calls);
  }
  spdlog::info("planner: waiting on the checker {:.2f} s{}", timed.total_seconds(), checker_time);
  report.checks_below_table = policy->checks_below_table();
  spdlog::info("planner: {} checks collided with the perceived table plane",
               report.checks_below_table);
  // The service's own split of its robot and trajectory answers.
  spdlog::info(
      "planner: robot and trajectory queries on the server: queue {:.2f} s, compute {:.2f} s "
      "(kinematics {:.2f} s, scoring {:.2f} s), {} rollouts, {} checks scored",
      1e-6 * st.timing.queue_us, 1e-6 * st.timing.compute_us, 1e-6 * st.timing.kinematics_us,
      1e-6 * st.timing.scoring_us, st.rollouts, st.checks_scored);
  if (recorder) {
    const absl::Status closed = recorder->Close();
    const planning::RecordingScorer::Counts rc = recorder->counts();
    spdlog::info("planner: recorded {} questions ({} of {} items), {} scenes, {} objects in {}{}",
                 rc.questions, rc.items_recorded, rc.items_asked, rc.scenes, rc.objects,
                 recorder->path(), closed.ok() ? "" : ": " + closed.ToString());
  }
  if (episode_recorder) {
    // The recorder's own time beside the episode's: what recording costs.
    const absl::Status closed = episode_recorder->Close();
    const record::McapWriterStats rs = episode_recorder->stats();
    spdlog::info(
        "planner: recorded {} messages ({} chunks, {:.1f} MB) in {}; recording took {:.3f} s of "
        "the episode's {:.1f} s ({:.2f}%){}",
        rs.messages, rs.chunks, rs.file_bytes / 1e6, config.record, episode_recorder->seconds(),
        report.wall_s, 100.0 * episode_recorder->seconds() / std::max(report.wall_s, 1e-9),
        closed.ok() ? "" : ": " + closed.ToString());
    std::string by_call;
    for (const auto& [call, seconds] : episode_recorder->seconds_by_call())
      by_call += fmt::format("{}{} {:.3f} s", by_call.empty() ? "" : ", ", call, seconds);
    spdlog::info("planner: recording time by call: {}", by_call);
  }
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
