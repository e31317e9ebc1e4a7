// `scn robot`: Franka Panda forward kinematics, inverse kinematics,
// self-collision and a benchmark, each printing one JSON document on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/common/random.h"
#include "core/common/stopwatch.h"
#include "core/engine/learned_checker.h"
#include "core/engine/robot_checker.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"
#include "core/world/synthetic.h"
#include "core/world/workcell_layout.h"
#include "tools/scn/commands.h"

namespace scn::tools {
namespace {

using json = nlohmann::json;
using panda::JointVector;

struct RobotArgs {
  std::vector<double> joints;
  std::vector<double> pose;
  std::vector<double> seed;
  double opening = 0.0;
  double margin = 0.0;
  int bench_configs = 100000;
  int bench_ik_poses = 1000;
  uint64_t bench_seed = 1;
  std::string bench_model;
  int bench_robot_configs = 4096;
};

void Print(const json& j) { std::printf("%s\n", j.dump(1).c_str()); }

[[noreturn]] void Fail(int code, const std::string& message) {
  Print(json{{"ok", false}, {"error", message}});
  throw CLI::RuntimeError(code);
}

JointVector ParseJoints(const std::vector<double>& v, const char* what) {
  if (v.size() != panda::kNumJoints) {
    Fail(kExitUsage, std::string(what) + ": expected 7 comma-separated joint angles (rad), got " +
                         std::to_string(v.size()));
  }
  JointVector q;
  for (int i = 0; i < panda::kNumJoints; ++i) {
    if (!std::isfinite(v[i])) Fail(kExitUsage, std::string(what) + ": joint angles must be finite");
    q[i] = v[i];
  }
  return q;
}

json JointsJson(const JointVector& q) { return std::vector<double>(q.data(), q.data() + q.size()); }

json PoseJson(const Pose& X) {
  Eigen::Quaterniond quat(X.linear());
  if (quat.w() < 0) quat.coeffs() = -quat.coeffs();  // one of the two signs, w >= 0
  return json{{"position", {X.translation().x(), X.translation().y(), X.translation().z()}},
              {"quaternion_wxyz", {quat.w(), quat.x(), quat.y(), quat.z()}}};
}

void RunFk(const RobotArgs& args) {
  const JointVector q = ParseJoints(args.joints, "--joints");
  if (!(args.opening >= 0.0 && args.opening <= panda::kMaxOpening)) {
    Fail(kExitUsage, "--opening must be in [0, 0.08] m");
  }
  const auto X_BF = panda::ForwardKinematics(q, args.opening);
  json frames = json::object();
  for (int f = 0; f < panda::kNumFrames; ++f) {
    frames[panda::FrameName(static_cast<panda::Frame>(f))] = PoseJson(X_BF[f]);
  }
  Print(json{{"ok", true},
             {"frame", "base (link0); metres, unit quaternion w x y z"},
             {"joints", JointsJson(q)},
             {"opening", args.opening},
             {"within_limits", panda::WithinLimits(q)},
             {"frames", frames}});
}

void RunIk(const RobotArgs& args) {
  if (args.pose.size() != 7) {
    Fail(kExitUsage,
         "--pose: expected x,y,z,qw,qx,qy,qz (7 values), got " + std::to_string(args.pose.size()));
  }
  Eigen::Quaterniond quat(args.pose[3], args.pose[4], args.pose[5], args.pose[6]);
  if (!(quat.norm() > 1e-9) || !std::isfinite(quat.norm())) {
    Fail(kExitUsage, "--pose: quaternion must be finite and non-zero");
  }
  quat.normalize();
  Pose target = Pose::Identity();
  target.linear() = quat.toRotationMatrix();
  target.translation() = Vec3(args.pose[0], args.pose[1], args.pose[2]);
  const JointVector seed =
      args.seed.empty() ? JointVector(Eigen::Map<const JointVector>(panda::kInitialConfiguration))
                        : ParseJoints(args.seed, "--seed");
  const auto t0 = SteadyClock::now();
  const auto solution = panda::SolveIk(target, seed);
  const double ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
  if (!solution.ok()) {
    Print(json{{"ok", false},
               {"code", absl::StatusCodeToString(solution.status().code())},
               {"error", std::string(solution.status().message())},
               {"time_ms", ms}});
    throw CLI::RuntimeError(kExitError);
  }
  Print(json{{"ok", true},
             {"joints", JointsJson(solution->q)},
             {"position_error_m", solution->position_error},
             {"rotation_error_rad", solution->rotation_error},
             {"attempts", solution->attempts},
             {"iterations", solution->iterations},
             {"distance_to_seed", (solution->q - panda::ClampToLimits(seed)).norm()},
             {"time_ms", ms}});
}

std::string PairName(const panda::LinkPair& p) {
  return std::string(panda::LinkName(p.a)) + "-" + panda::LinkName(p.b);
}

void RunSelfCollision(const RobotArgs& args) {
  const JointVector q = ParseJoints(args.joints, "--joints");
  const panda::SelfCollisionChecker checker;
  const auto r = checker.Check(q, args.margin);
  json colliding = json::array();
  for (size_t k = 0; k < checker.pairs().size(); ++k) {
    if ((r.colliding_pairs >> k) & 1) colliding.push_back(PairName(checker.pairs()[k]));
  }
  Print(json{{"ok", true},
             {"joints", JointsJson(q)},
             {"within_limits", r.within_limits},
             {"in_collision", r.in_collision},
             {"valid", r.valid()},
             {"margin_m", args.margin},
             {"min_distance_m", r.min_distance},
             {"closest_pair", r.closest_pair >= 0 ? PairName(checker.pairs()[r.closest_pair]) : ""},
             {"colliding_pairs", colliding}});
}

std::vector<double> RandomConfigurations(int n, Rng& rng) {
  std::vector<double> q(static_cast<size_t>(n) * panda::kNumJoints);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < panda::kNumJoints; ++j) {
      q[i * panda::kNumJoints + j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
    }
  }
  return q;
}

json IkStats(std::vector<double> times_ms, int solved, int n) {
  std::sort(times_ms.begin(), times_ms.end());
  return json{{"poses", n},
              {"success_rate", static_cast<double>(solved) / n},
              {"median_ms", times_ms[n / 2]},
              {"p90_ms", times_ms[(9 * n) / 10]},
              {"max_ms", times_ms.back()}};
}

// Learned robot checks: configurations whose hands reach into the scene
// volume (IK on random hand-down targets above the table, then jittered),
// base at the table's -x edge, a synthetic table scene, an attached object
// in the hand; one RobotCollisionChecker::Check call per batch.
json LearnedRobotBench(const RobotArgs& args, Rng& rng) {
  auto learned = LearnedChecker::Load(args.bench_model);
  if (!learned.ok()) Fail(kExitError, std::string(learned.status().message()));
  std::shared_ptr<const CollisionChecker> checker = *std::move(learned);
  auto robot = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn());
  if (!robot.ok()) Fail(kExitError, std::string(robot.status().message()));
  const PairSample pair = MakeSyntheticPair(args.bench_seed);
  auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  if (!scene.ok() || !object.ok()) Fail(kExitError, "encoding the benchmark scene failed");

  const Pose X_MB = DefaultWorkcellLayout().X_BM().inverse();
  const JointVector home = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
  std::vector<JointVector> reached;
  while (reached.size() < 256) {
    Pose X_MT = Pose::Identity();
    X_MT.linear() = (Eigen::AngleAxisd(rng.Uniform(-M_PI, M_PI), Vec3::UnitZ()) *
                     Eigen::AngleAxisd(M_PI, Vec3::UnitX()))
                        .toRotationMatrix();
    X_MT.translation() = Vec3(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.5, 0.5), rng.Uniform(0.05, 0.25));
    auto ik = panda::SolveIk(X_MB.inverse() * X_MT, home);
    if (ik.ok()) reached.push_back(ik->q);
  }
  const int Q = args.bench_robot_configs;
  std::vector<double> q(static_cast<size_t>(Q) * panda::kNumJoints);
  for (int i = 0; i < Q; ++i)
    for (int j = 0; j < panda::kNumJoints; ++j)
      q[i * panda::kNumJoints + j] = std::clamp(reached[i % reached.size()][j] + rng.Uniform(-0.05, 0.05),
                                                panda::kLowerLimits[j], panda::kUpperLimits[j]);

  json out{{"model", args.bench_model}, {"configs_per_call", Q}, {"threads", "all"}};
  auto time_checks = [&](bool attached, bool self, const char* key) {
    RobotQuery query;
    query.joints = q.data();
    query.num_configs = Q;
    query.X_MB = X_MB;
    query.attached = attached ? object->get() : nullptr;
    query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.15));
    query.self_collision = self;
    query.return_links = true;
    RobotResult r;
    if (!(*robot)->Check(**scene, query, &r).ok()) Fail(kExitError, "robot check failed");  // warm
    std::vector<double> times;
    const auto start = SteadyClock::now();
    while (times.size() < 5 || SecondsSince(start) < 2.0) {
      const auto t0 = SteadyClock::now();
      if (!(*robot)->Check(**scene, query, &r).ok()) Fail(kExitError, "robot check failed");
      times.push_back(SecondsSince(t0));
    }
    std::sort(times.begin(), times.end());
    const double med = times[times.size() / 2];
    int64_t in = 0;
    for (uint8_t f : r.link_out_of_volume) in += f == 0;
    int64_t hits = 0;
    for (int i = 0; i < Q; ++i) hits += r.probabilities[i] > checker->capabilities().default_threshold;
    out[key] = {{"links", r.num_links},
                {"self_collision", self},
                {"configs_per_s", Q / med},
                {"us_per_config", 1e6 * med / Q},
                {"link_poses_in_volume_fraction", double(in) / r.link_out_of_volume.size()},
                {"configs_in_collision_fraction", double(hits) / Q}};
  };
  time_checks(true, false, "links_and_attached_object");
  time_checks(true, true, "links_attached_object_and_self_collision");
  time_checks(false, false, "links_only");
  return out;
}

void RunBench(const RobotArgs& args) {
  if (args.bench_configs < 1000 || args.bench_ik_poses < 10) {
    Fail(kExitUsage, "--configs must be >= 1000 and --ik-poses >= 10");
  }
  Rng rng(args.bench_seed);
  const int n = args.bench_configs;
  const std::vector<double> q = RandomConfigurations(n, rng);
  json out{{"ok", true}, {"configs", n}};

  // FK, all 12 frames, one thread: a reused output block (compute only).
  {
    Pose X_BF[panda::kNumFrames];
    double sink = 0;
    const auto t0 = SteadyClock::now();
    for (int i = 0; i < n; ++i) {
      panda::ForwardKinematics(&q[i * panda::kNumJoints], 0.04, X_BF);
      sink += X_BF[panda::kNumFrames - 1].translation().x();
    }
    const double s = SecondsSince(t0);
    out["fk_single_thread_configs_per_s"] = n / s;
    out["fk_check_sum"] = sink;
  }
  // FK batch into a caller-owned n x 12 buffer (core/common's shared pool).
  {
    const int batch = std::min(n, 10000);
    std::vector<Pose> X_BF(static_cast<size_t>(batch) * panda::kNumFrames);
    panda::ForwardKinematicsBatch(q.data(), batch, 0.04, X_BF.data());  // first touch
    const auto t0 = SteadyClock::now();
    int done = 0;
    for (int off = 0; off + batch <= n; off += batch) {
      panda::ForwardKinematicsBatch(&q[off * panda::kNumJoints], batch, 0.04, X_BF.data());
      done += batch;
    }
    out["fk_batch_configs_per_s"] = done / SecondsSince(t0);
  }
  // TCP pose + Jacobian (the IK inner loop's kinematics).
  {
    Pose X_BT;
    panda::Jacobian J;
    double sink = 0;
    const auto t0 = SteadyClock::now();
    for (int i = 0; i < n; ++i) {
      panda::TcpPoseAndJacobian(&q[i * panda::kNumJoints], &X_BT, &J);
      sink += J(0, 0);
    }
    out["tcp_jacobian_per_s"] = n / SecondsSince(t0);
    out["jacobian_check_sum"] = sink;
  }
  // IK on random reachable poses: from the reference's initial
  // configuration, and from a seed near the generating configuration.
  {
    const int m = args.bench_ik_poses;
    const JointVector home = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
    std::vector<double> far_ms, near_ms;
    int far_ok = 0, near_ok = 0;
    double worst_p = 0, worst_r = 0;
    for (int k = 0; k < m; ++k) {
      JointVector q_true;
      for (int j = 0; j < panda::kNumJoints; ++j) {
        q_true[j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
      }
      const Pose target = panda::TcpPose(q_true);
      auto t0 = SteadyClock::now();
      const auto far = panda::SolveIk(target, home);
      far_ms.push_back(SecondsSince(t0) * 1e3);
      if (far.ok()) {
        ++far_ok;
        const Pose X = panda::TcpPose(far->q);
        worst_p = std::max(worst_p, (X.translation() - target.translation()).norm());
        worst_r =
            std::max(worst_r, Eigen::AngleAxisd(X.linear() * target.linear().transpose()).angle());
      }
      JointVector near_seed = q_true;
      for (int j = 0; j < panda::kNumJoints; ++j) near_seed[j] += rng.Uniform(-0.2, 0.2);
      t0 = SteadyClock::now();
      const auto near = panda::SolveIk(target, near_seed);
      near_ms.push_back(SecondsSince(t0) * 1e3);
      near_ok += near.ok();
    }
    out["ik_from_initial_configuration"] = IkStats(far_ms, far_ok, m);
    out["ik_from_initial_configuration"]["worst_position_error_m"] = worst_p;
    out["ik_from_initial_configuration"]["worst_rotation_error_rad"] = worst_r;
    out["ik_from_nearby_seed"] = IkStats(near_ms, near_ok, m);
  }
  // Self-collision, one thread and batched.
  {
    const panda::SelfCollisionChecker checker;
    int colliding = 0;
    const auto t0 = SteadyClock::now();
    for (int i = 0; i < n; ++i) {
      colliding +=
          checker.Check(Eigen::Map<const JointVector>(&q[i * panda::kNumJoints])).in_collision;
    }
    out["self_collision_single_thread_checks_per_s"] = n / SecondsSince(t0);
    out["self_collision_fraction_of_random_configs"] = static_cast<double>(colliding) / n;
    std::vector<panda::SelfCollisionResult> results(n);
    checker.CheckBatch(q.data(), n, 0.0, results.data());  // first touch
    const auto t1 = SteadyClock::now();
    checker.CheckBatch(q.data(), n, 0.0, results.data());
    out["self_collision_batch_checks_per_s"] = n / SecondsSince(t1);
    out["self_collision_pairs"] = checker.pairs().size();
  }
  if (!args.bench_model.empty()) out["learned"] = LearnedRobotBench(args, rng);
  Print(out);
}

}  // namespace

void RegisterRobotCommand(CLI::App& app) {
  auto args = std::make_shared<RobotArgs>();
  CLI::App* robot = app.add_subcommand(
      "robot", "Franka Panda kinematics, IK and self-collision (JSON on stdout)");
  robot->require_subcommand(1);

  CLI::App* fk = robot->add_subcommand(
      "fk", "Forward kinematics: poses of link1..link8, hand, tcp and fingers in the base frame");
  fk->add_option("--joints", args->joints, "7 joint angles (rad), comma-separated")
      ->required()
      ->delimiter(',')
      ->allow_extra_args(false);
  fk->add_option("--opening", args->opening, "total finger opening (m), 0 to 0.08")
      ->capture_default_str();
  fk->callback([args] { RunFk(*args); });

  CLI::App* ik = robot->add_subcommand("ik", "Inverse kinematics for a TCP pose in the base frame");
  ik->add_option("--pose", args->pose, "x,y,z,qw,qx,qy,qz (m, unit quaternion)")
      ->required()
      ->delimiter(',')
      ->allow_extra_args(false);
  ik->add_option("--seed", args->seed,
                 "7 joint angles (rad) to start from; default: the reference initial configuration")
      ->delimiter(',')
      ->allow_extra_args(false);
  ik->callback([args] { RunIk(*args); });

  CLI::App* sc = robot->add_subcommand(
      "self-collision", "Capsule self-collision and joint-limit check of a configuration");
  sc->add_option("--joints", args->joints, "7 joint angles (rad), comma-separated")
      ->required()
      ->delimiter(',')
      ->allow_extra_args(false);
  sc->add_option("--margin", args->margin, "safety margin (m): closer pairs count as colliding")
      ->capture_default_str();
  sc->callback([args] { RunSelfCollision(*args); });

  CLI::App* bench = robot->add_subcommand(
      "bench", "Measure FK configs/s, IK success and time, self-collision checks/s, learned robot checks/s");
  bench
      ->add_option("--configs", args->bench_configs,
                   "random configurations for FK and self-collision")
      ->capture_default_str();
  bench->add_option("--ik-poses", args->bench_ik_poses, "random reachable poses for IK")
      ->capture_default_str();
  bench->add_option("--seed", args->bench_seed, "random seed")->capture_default_str();
  bench->add_option("--model", args->bench_model,
                    "learned model file: also time learned robot checks (10 links + an attached "
                    "object) through the query engine");
  bench->add_option("--robot-configs", args->bench_robot_configs,
                    "configurations per learned robot-check call")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  bench->callback([args] { RunBench(*args); });
}

}  // namespace scn::tools
