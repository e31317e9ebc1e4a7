// bench-mppi: the time of one MPPI policy call (core/planning/mppi.h) with
// the in-process learned scorer on a generated table scene, at the issue's
// size (T = 300 rollouts, H = 40 steps, 10 checks a segment: 120,000
// configurations) and over T and H. In-process is the lower bound of a call
// through the collision service (which adds transport and batching).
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
#include "core/robot/ik.h"
#include "core/robot/link_geometry.h"
#include "core/world/synthetic.h"
#include "core/world/workcell_layout.h"
#include "scn_shipped_model.h"
#include "tools/scn/commands.h"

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
};

// Forwards to a scorer and adds up the time spent in configuration calls,
// so the report splits a policy call into scoring and the planner's own work.
class TimedScorer : public planning::ConfigurationScorer {
 public:
  explicit TimedScorer(planning::ConfigurationScorer* inner) : inner_(inner) {}
  absl::Status SetScene(const float* c, int64_t n) override { return inner_->SetScene(c, n); }
  absl::StatusOr<planning::ObjectHandle> AddObject(const float* c, int64_t n) override {
    return inner_->AddObject(c, n);
  }
  absl::Status ReleaseObject(const planning::ObjectHandle& o) override {
    return inner_->ReleaseObject(o);
  }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& q,
                                   RobotResult* r) const override {
    const auto t0 = Clock::now();
    absl::Status st = inner_->ScoreConfigurations(q, r);
    seconds_ += SecondsSince(t0);
    return st;
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle& o, const float* poses, int64_t n,
                                float* p, uint8_t* oov) const override {
    return inner_->ScoreObjectPoses(o, poses, n, p, oov);
  }
  double threshold() const override { return inner_->threshold(); }
  mutable double seconds_ = 0;

 private:
  planning::ConfigurationScorer* inner_;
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
  TimedScorer scorer(&in_process);
  if (auto st = scorer.SetScene(scene_B.data(), scene_B.rows()); !st.ok())
    return Fail(std::string(st.message()));
  auto held = scorer.AddObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  if (!held.ok()) return Fail(std::string(held.status().message()));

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

  // One row: the median and best of `repeats` calls after one warm-up call.
  auto time_call = [&](int T, int H, bool with_object, bool skip) -> json {
    planning::MppiOptions o;
    o.method = a.weighted ? planning::MppiMethod::kWeighted : planning::MppiMethod::kBestOfN;
    o.rollouts = T;
    o.horizon = H;
    o.checks_per_segment = a.checks;
    o.seed = a.seed;
    o.skip_beyond_best = skip;
    auto mppi = planning::MppiPlanner::Create(o);
    if (!mppi.ok()) return json{{"error", std::string(mppi.status().message())}};
    const planning::ObjectHandle object = with_object ? *held : planning::ObjectHandle{};
    std::vector<double> total, scoring;
    planning::MppiResult last;
    for (int r = 0; r <= a.repeats; ++r) {
      scorer.seconds_ = 0;
      const auto t0 = Clock::now();
      auto plan = mppi->Plan(scorer, q0, goals, 0.08, object, X_HO);
      const double s = SecondsSince(t0);
      if (!plan.ok()) return json{{"error", std::string(plan.status().message())}};
      if (r == 0) continue;  // warm-up: first-touch of the buffers
      total.push_back(s);
      scoring.push_back(scorer.seconds_);
      last = *std::move(plan);
    }
    std::sort(total.begin(), total.end());
    std::sort(scoring.begin(), scoring.end());
    const int64_t configs = last.configurations_checked;
    json row{
        {"rollouts", T},
        {"horizon", H},
        {"checks_per_segment", a.checks},
        {"held_object", with_object},
        {"skip_beyond_best", skip},
        {"configurations", configs},
        {"median_s", total[total.size() / 2]},
        {"best_s", total.front()},
        {"median_scoring_s", scoring[scoring.size() / 2]},
        {"us_per_configuration", 1e6 * total[total.size() / 2] / std::max<int64_t>(configs, 1)},
        {"goal_distance_rad", (goals[0] - q0).norm()},
        {"plan_waypoints", last.trajectory.size()},
        {"plan_cost", last.cost}};
    std::printf("| %4d | %3d | %2d | %-4s | %-4s | %8lld | %8.3f | %8.3f | %8.3f | %6.2f |\n", T, H,
                a.checks, with_object ? "yes" : "no", skip ? "yes" : "no",
                static_cast<long long>(configs), row["median_s"].get<double>(),
                row["best_s"].get<double>(), row["median_scoring_s"].get<double>(),
                row["us_per_configuration"].get<double>());
    std::fflush(stdout);
    return row;
  };

  json out{{"model", a.model},
           {"precision", a.precision},
           {"threads", a.threads},
           {"points_per_link", a.points_per_link},
           {"method", a.weighted ? "weighted" : "best-of-n"},
           {"repeats", a.repeats},
           {"scene_points", scene_B.rows()},
           {"goal_distance_rad", (goal->q - q0).norm()}};
  std::printf(
      "| T | H | C | held object | skip beyond best | configurations | median s | best s | "
      "scoring s | us/config |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  // Every segment checked (the fixed workload), then the default.
  out["headline"] = time_call(a.rollouts, a.horizon, false, false);
  out["headline_held_object"] = time_call(a.rollouts, a.horizon, true, false);
  out["headline_skip_beyond_best"] = time_call(a.rollouts, a.horizon, false, true);
  out["reference_200x40"] = time_call(200, 40, false, false);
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
      "time one MPPI policy call with the in-process learned scorer, and its scaling");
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
  cmd->callback([a]() {
    EnsurePassiveOpenMpWait();
    const int rc = RunBenchMppi(*a);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace scn::tools
