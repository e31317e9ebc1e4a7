// The control-step benchmark: how long executing and checking one 50 ms
// control step takes, so that a 20 Hz policy never waits on the simulator.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <vector>

#include "core/geometry/pose.h"
#include "core/robot/ik.h"
#include "sim_driver/driver.h"

namespace scn::sim_driver {

int RunControlStepBenchmark(const DriverConfig& config, int steps) {
  using Clock = std::chrono::steady_clock;
  auto wc_or = sim::Workcell::Create(config.workcell);
  if (!wc_or.ok()) {
    std::fprintf(stderr, "%s\n", wc_or.status().ToString().c_str());
    return 1;
  }
  sim::Workcell& wc = **wc_or;
  sim::SceneSpec spec;
  spec.seed = config.initial_seed;
  spec.num_objects = config.initial_objects;
  spec.objects_dir = config.objects_dir;
  if (auto st = wc.Reset(spec); !st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    return 1;
  }
  // Goals: the hand pointing down, 12 cm above the table among the objects.
  std::vector<panda::JointVector> goals;
  panda::JointVector seed = sim::Workcell::StartConfiguration();
  for (const Vec3& p_W : {Vec3(0.05, -0.2, 0.12), Vec3(0.15, 0.2, 0.12), Vec3(0.25, 0.0, 0.2)}) {
    Pose X_WT = Pose::Identity();
    X_WT.linear() = AxisAngle(Vec3::UnitX(), M_PI);
    X_WT.translation() = p_W;
    auto ik = panda::SolveIk(wc.X_WB().inverse() * X_WT, seed);
    if (ik.ok()) goals.push_back(ik->q), seed = ik->q;
  }
  if (goals.empty()) {
    std::fprintf(stderr, "benchmark: no reachable goal\n");
    return 1;
  }
  // Wall time, and the thread's CPU time (what the step costs when the
  // machine is not shared: wall-time tails include preemption by other jobs).
  auto cpu_ms = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  std::vector<double> ms, cpu;
  std::vector<int> checks;
  size_t next = 0;
  const auto start = Clock::now();
  while (static_cast<int>(ms.size()) < steps) {
    if (!wc.moving()) {
      if (!wc.StartTrajectory({{goals[next++ % goals.size()]}}).ok()) break;
    }
    const auto t0 = Clock::now();
    const double c0 = cpu_ms();
    const sim::MotionProgress p = wc.Advance(0.05);
    cpu.push_back(cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    checks.push_back(p.checks);
  }
  const double total_s = std::chrono::duration<double>(Clock::now() - start).count();
  std::vector<double> depth_ms;
  for (int i = 0; i < 10; ++i) {
    const auto t0 = Clock::now();
    (void)wc.CaptureDepth(false);
    depth_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
  };
  const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
  const double mean_checks = std::accumulate(checks.begin(), checks.end(), 0.0) / checks.size();
  const sim::EpisodeMetrics& m = wc.metrics();
  std::printf(
      "# scn_sim_driver --bench: %d control steps of 50 ms, %zu objects, robot %s, %.0f Hz "
      "control\n",
      steps, wc.Objects().size(), wc.robot_model().from_meshes() ? "meshes" : "built-in",
      wc.options().control_rate_hz);
  std::printf("| measure | value |\n| --- | --- |\n");
  std::printf("| execute + check one 50 ms step, mean | %.3f ms |\n", mean);
  std::printf("| wall p50 / p99 / max | %.3f / %.3f / %.3f ms |\n", pct(ms, 0.5), pct(ms, 0.99),
              pct(ms, 1.0));
  std::printf("| thread CPU mean / p99 / max | %.3f / %.3f / %.3f ms |\n",
              std::accumulate(cpu.begin(), cpu.end(), 0.0) / cpu.size(), pct(cpu, 0.99),
              pct(cpu, 1.0));
  std::printf("| collision checks per step, mean | %.1f |\n", mean_checks);
  std::printf("| real-time factor (robot time / compute time) | %.0fx |\n", steps * 0.05 / total_s);
  std::printf("| contact events during the run | %zu |\n", m.collisions.size());
  std::printf("| CaptureDepth %dx%d with the robot, mean | %.2f ms |\n",
              wc.camera().intrinsics.width, wc.camera().intrinsics.height,
              std::accumulate(depth_ms.begin(), depth_ms.end(), 0.0) / depth_ms.size());
  return 0;
}

}  // namespace scn::sim_driver
