// bench-mppi: the time of one MPPI policy call (core/planning/mppi.h) with
// the learned scorer on a generated table scene, at the size (T =
// 300 rollouts, H = 40 steps, 10 checks a segment: 120,000 configurations)
// and 200 x 40 x 10, over T and H. With --target ADDR the same calls also
// go through a running scn_server (client/service_scorer.h), side by side
// with the in-process ones (core/benchmarks/policy_call_benchmark.h), and
// each path is timed through the trajectory query and through the
// configuration query it replaced ("configurations" rows).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/common/file_io.h"
#include "core/common/openmp_env.h"
#include "core/common/stopwatch.h"
#include "core/engine/learned_checker.h"
#include "core/engine/robot_checker.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/mppi.h"
#include "core/benchmarks/policy_call_benchmark.h"
#include "core/robot/ik.h"
#include "core/robot/link_geometry.h"
#include "core/world/synthetic.h"
#include "core/world/workcell_layout.h"
#include "scn_shipped_model.h"
#include "tools/scn/commands.h"
#ifdef SCN_HAVE_SERVICE
#include "client/replicated_client.h"
#include "client/service_scorer.h"
#endif

namespace scn::tools {
namespace {

using json = nlohmann::json;
using Clock = SteadyClock;

struct BenchMppiArgs {
  std::string model = SCN_SHIPPED_MODEL_PATH;
  std::string precision = "float32";
  int threads = 0;
  int points_per_link = 1024;
  int rollouts = 300, horizon = 40, checks = 10;
  int repeats = 5;
  bool scaling = true;
  bool weighted = false;
  uint64_t seed = 1;
  std::string json_path;
  std::string target;          // host:port of a scn_server; empty: in process only
  std::string checker;         // the server's checker (empty: its default)
  bool configurations = true;  // also time the configuration path (before the trajectory query)
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return kExitError;
}

int RunBenchMppi(const BenchMppiArgs& a) {
  LearnedCheckerOptions lo;
  lo.threads = a.threads;
  auto precision = ParseEnginePrecision(a.precision);
  if (!precision.ok()) return Fail(std::string(precision.status().message()));
  lo.precision = *precision;
  auto learned = LearnedChecker::Load(a.model, lo);
  if (!learned.ok()) return Fail(std::string(learned.status().message()));
  std::shared_ptr<const CollisionChecker> checker = *std::move(learned);
  auto robot = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(),
                                             a.points_per_link);
  if (!robot.ok()) return Fail(std::string(robot.status().message()));

  // The table scene (a table and boxes, core/world/synthetic.h) in M, the
  // robot base where the workcell layout puts it; the planner works in B.
  const Pose X_MB = DefaultWorkcellLayout().X_BM().inverse();
  const PairSample pair = MakeSyntheticPair(a.seed);
  PointCloud scene_B = pair.scene_cloud_M;
  for (Eigen::Index i = 0; i < scene_B.rows(); ++i)
    scene_B.row(i) = (X_MB.inverse() * pair.scene_cloud_M.row(i).cast<double>().transpose())
                         .cast<float>()
                         .transpose();
  planning::InProcessScorer in_process(*std::move(robot), X_MB);
  if (auto st = in_process.SetScene(scene_B.data(), scene_B.rows()); !st.ok())
    return Fail(std::string(st.message()));
  auto held = in_process.AddObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  if (!held.ok()) return Fail(std::string(held.status().message()));
  benchmarks::ConfigurationPathScorer in_process_configs(&in_process);

  // The scorers side by side: in process, then (with --target) through the
  // service, each also along the configuration path it replaced.
  struct Entry {
    benchmarks::PolicyScorer scorer;
    planning::ObjectHandle held;
  };
  std::vector<Entry> entries;
  entries.push_back({{"in-process", &in_process, {}, nullptr}, *held});
  if (a.configurations)
    entries.push_back({{"in-process configurations", &in_process_configs, {}, nullptr}, *held});
#ifdef SCN_HAVE_SERVICE
  std::unique_ptr<client::ReplicatedClient> service;
  std::unique_ptr<client::ServiceScorer> remote;
  std::unique_ptr<benchmarks::ConfigurationPathScorer> remote_configs;
  planning::ObjectHandle remote_held;
  client::QueryTiming seen;  // the service scorer's summed timing at the last split
  auto take_split = [&]() {
    const client::QueryTiming now = remote->stats().timing;
    benchmarks::ScorerCallSplit s;
    s.client_encode = 1e-6 * static_cast<double>(now.client_encode_us - seen.client_encode_us);
    s.client_decode = 1e-6 * static_cast<double>(now.client_decode_us - seen.client_decode_us);
    s.server_queue = 1e-6 * static_cast<double>(now.queue_us - seen.queue_us);
    s.server_kinematics = 1e-6 * static_cast<double>(now.kinematics_us - seen.kinematics_us);
    s.server_scoring = 1e-6 * static_cast<double>(now.scoring_us - seen.scoring_us);
    s.server_compute = 1e-6 * static_cast<double>(now.compute_us - seen.compute_us);
    seen = now;
    return s;
  };
  if (!a.target.empty()) {
    client::ReplicatedClientOptions ro;
    ro.client.target = a.target;
    auto c = client::ReplicatedClient::Create(ro);
    if (!c.ok()) return Fail(std::string(c.status().message()));
    service = *std::move(c);
    client::ServiceScorerOptions so;
    so.checker = a.checker;
    so.X_BM = X_MB.inverse();
    auto r = client::ServiceScorer::Create(service.get(), so);
    if (!r.ok()) return Fail(std::string(r.status().message()));
    remote = *std::move(r);
    if (auto st = remote->SetScene(scene_B.data(), scene_B.rows()); !st.ok())
      return Fail(std::string(st.message()));
    auto h = remote->AddObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
    if (!h.ok()) return Fail(std::string(h.status().message()));
    remote_held = *h;
    remote_configs = std::make_unique<benchmarks::ConfigurationPathScorer>(remote.get());
    entries.push_back({{"service", remote.get(), {}, take_split}, remote_held});
    if (a.configurations)
      entries.push_back(
          {{"service configurations", remote_configs.get(), {}, take_split}, remote_held});
  }
#else
  if (!a.target.empty()) return Fail("--target: this scn was built without the service client");
#endif

  // Start at the reference's initial configuration; the goal a hand-down
  // grasp over the table's far side.
  const panda::JointVector q0 = Eigen::Map<const panda::JointVector>(panda::kInitialConfiguration);
  Pose X_MT = Pose::Identity();
  X_MT.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  X_MT.translation() = Vec3(0.1, 0.3, 0.12);
  auto goal = panda::SolveIk(X_MB.inverse() * X_MT, q0);
  if (!goal.ok()) return Fail("no IK for the benchmark goal");
  // The same direction 1 rad away (half the horizon), where checking only up
  // to each rollout's lowest-cost waypoint saves about half the checks.
  const panda::JointVector q_near = q0 + (goal->q - q0) / (goal->q - q0).norm();
  std::vector<panda::JointVector> goals = {goal->q};
  const Pose X_HO(Eigen::Translation3d(0, 0, 0.15));

  // One shape: every scorer's median and best of `repeats` calls, side by
  // side, after one warm-up call each.
  auto time_call = [&](int T, int H, bool with_object, bool skip) -> json {
    benchmarks::PolicyCallOptions po;
    planning::MppiOptions& o = po.mppi;
    o.method = a.weighted ? planning::MppiMethod::kWeighted : planning::MppiMethod::kBestOfN;
    o.rollouts = T;
    o.horizon = H;
    o.checks_per_segment = a.checks;
    o.seed = a.seed;
    o.skip_beyond_best = skip;
    o.collision_threshold = in_process.threshold();
    po.repeats = a.repeats;
    std::vector<benchmarks::PolicyScorer> scorers;
    for (const Entry& e : entries) {
      benchmarks::PolicyScorer ps = e.scorer;
      if (with_object) ps.held = e.held;
      scorers.push_back(ps);
    }
    bool same = false;
    auto rows = benchmarks::TimePolicyCalls(scorers, q0, goals, 0.08, X_HO, po, &same);
    if (!rows.ok()) return json{{"error", std::string(rows.status().message())}};
    json out{{"rollouts", T},
             {"horizon", H},
             {"checks_per_segment", a.checks},
             {"held_object", with_object},
             {"skip_beyond_best", skip},
             {"goal_distance_rad", (goals[0] - q0).norm()},
             {"same_plans", same}};
    const double base = rows->front().median_s;
    json list = json::array();
    for (const benchmarks::PolicyCallRow& r : *rows) {
      const benchmarks::ScorerCallSplit& sp = r.median_split;
      list.push_back({{"scorer", r.scorer},
                      {"configurations", r.configurations},
                      {"median_s", r.median_s},
                      {"best_s", r.best_s},
                      {"median_scoring_s", r.median_scoring_s},
                      {"ratio_to_in_process", r.median_s / base},
                      {"client_encode_s", sp.client_encode},
                      {"client_decode_s", sp.client_decode},
                      {"server_queue_s", sp.server_queue},
                      {"server_kinematics_s", sp.server_kinematics},
                      {"server_scoring_s", sp.server_scoring},
                      {"server_compute_s", sp.server_compute},
                      {"plan_waypoints", r.plan_waypoints},
                      {"plan_cost", r.plan_cost}});
      std::printf(
          "| %4d | %3d | %2d | %-3s | %-3s | %-25s | %7lld | %7.1f | %7.1f | %7.1f | %5.2f | %6.1f | "
          "%6.1f | %6.1f | %6.1f |\n",
          T, H, a.checks, with_object ? "yes" : "no", skip ? "yes" : "no", r.scorer.c_str(),
          static_cast<long long>(r.configurations), 1e3 * r.median_s, 1e3 * r.best_s,
          1e3 * r.median_scoring_s, r.median_s / base, 1e3 * sp.client_encode,
          1e3 * sp.client_decode, 1e3 * sp.server_kinematics, 1e3 * sp.server_scoring);
    }
    std::fflush(stdout);
    out["scorers"] = list;
    return out;
  };

  json out{{"model", a.model},
           {"precision", a.precision},
           {"threads", a.threads},
           {"points_per_link", a.points_per_link},
           {"method", a.weighted ? "weighted" : "best-of-n"},
           {"repeats", a.repeats},
           {"target", a.target},
           {"scene_points", scene_B.rows()},
           {"goal_distance_rad", (goal->q - q0).norm()}};
  std::printf(
      "| T | H | C | held | skip | scorer | configurations | median ms | best ms | scoring ms | "
      "x in-process | encode ms | decode ms | server kinematics ms | server scoring ms |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  // Every segment checked (the fixed workload), then the default.
  out["headline"] = time_call(a.rollouts, a.horizon, false, false);
  out["reference_200x40"] = time_call(200, 40, false, false);
  out["headline_held_object"] = time_call(a.rollouts, a.horizon, true, false);
  out["headline_skip_beyond_best"] = time_call(a.rollouts, a.horizon, false, true);
  out["reference_200x40_skip_beyond_best"] = time_call(200, 40, false, true);
  goals = {q_near};
  out["near_goal"] = time_call(a.rollouts, a.horizon, false, false);
  out["near_goal_skip_beyond_best"] = time_call(a.rollouts, a.horizon, false, true);
  goals = {goal->q};
  if (a.scaling) {
    json rows = json::array();
    for (int T : {50, 100, 200, 400}) rows.push_back(time_call(T, a.horizon, false, false));
    for (int H : {10, 20, 30}) rows.push_back(time_call(a.rollouts, H, false, false));
    out["scaling"] = rows;
  }
  if (!a.json_path.empty()) {
    if (auto st = WriteFile(a.json_path, out.dump(1) + "\n"); !st.ok())
      return Fail(std::string(st.message()));
  }
  return kExitOk;
}

}  // namespace

void RegisterBenchMppiCommand(CLI::App& app) {
  auto a = std::make_shared<BenchMppiArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench-mppi",
      "time one MPPI policy call with the learned scorer, in process and (--target) through "
      "the service, and its scaling");
  cmd->add_option("--model", a->model, "learned model file")->capture_default_str();
  cmd->add_option("--precision", a->precision, "float32, bf16 or bf16-full")->capture_default_str();
  cmd->add_option("--threads", a->threads, "checker threads (0 = all)")->capture_default_str();
  cmd->add_option("--points-per-link", a->points_per_link, "points sampled per robot link")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--rollouts", a->rollouts, "T of the headline row")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--horizon", a->horizon, "H of the headline row")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--checks", a->checks, "interpolated checks per segment")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--repeats", a->repeats, "timed calls per row (after one warm-up)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("!--no-scaling", a->scaling, "skip the scaling rows over T and H");
  cmd->add_flag("--weighted", a->weighted, "time the weighted MPPI variant instead of best-of-N");
  cmd->add_option("--seed", a->seed, "scene and sampling seed")->capture_default_str();
  cmd->add_option("--json", a->json_path, "write the results as JSON");
  cmd->add_option("--target", a->target,
                  "host:port of a running scn_server: time the same calls through it, side by "
                  "side with the in-process ones");
  cmd->add_option("--checker", a->checker, "with --target: the server's checker (default: its own)");
  cmd->add_flag("!--no-configurations", a->configurations,
                "skip the rows that score every check as a configuration (the path before the "
                "trajectory query)");
  cmd->callback([a]() {
    EnsurePassiveOpenMpWait();
    const int rc = RunBenchMppi(*a);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace scn::tools
