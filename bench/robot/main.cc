// scn_robot_bench: the per-configuration cost of the robot model's pieces
// that every robot and trajectory query pays before any checker scores a
// link (forward kinematics, the self-collision capsules from those frames),
// on one thread, so that the policy call's "kinematics" share can be split
// and a change to either measured by itself; and the planner's table-plane
// test, which every trajectory check pays in the planner. Random in-limit configurations,
// the MPPI wave's size by default.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "core/common/random.h"
#include "core/planning/table_plane_scorer.h"
#include "core/robot/kinematics.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"

namespace {

using scn::Pose;
namespace panda = scn::panda;

std::vector<double> RandomConfigurations(int64_t n, uint64_t seed) {
  scn::Rng rng(seed);
  std::vector<double> q(n * panda::kNumJoints);
  for (int64_t i = 0; i < n; ++i)
    for (int j = 0; j < panda::kNumJoints; ++j)
      q[i * panda::kNumJoints + j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
  return q;
}

// Every frame of each configuration (row-major n x 7), fingers open.
std::vector<Pose> FramesOf(const std::vector<double>& q) {
  const int64_t n = static_cast<int64_t>(q.size()) / panda::kNumJoints;
  std::vector<Pose> frames(n * panda::kNumFrames);
  for (int64_t i = 0; i < n; ++i)
    panda::ForwardKinematics(q.data() + i * panda::kNumJoints, 0.08,
                             frames.data() + i * panda::kNumFrames);
  return frames;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const int64_t n = state.range(0);
  const std::vector<double> q = RandomConfigurations(n, 1);
  std::vector<Pose> frames(n * panda::kNumFrames);
  for (auto _ : state) {
    for (int64_t i = 0; i < n; ++i)
      panda::ForwardKinematics(q.data() + i * panda::kNumJoints, 0.08,
                               frames.data() + i * panda::kNumFrames);
    benchmark::DoNotOptimize(frames.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

void BM_SelfCollisionFromFrames(benchmark::State& state) {
  const int64_t n = state.range(0);
  const std::vector<double> q = RandomConfigurations(n, 2);
  const std::vector<Pose> frames = FramesOf(q);
  const panda::SelfCollisionChecker checker;
  std::vector<panda::SelfCollisionResult> out(n);
  for (auto _ : state) {
    // n below the checker's parallel threshold stays on this thread.
    for (int64_t i = 0; i < n; i += 512) {
      const int64_t m = std::min<int64_t>(512, n - i);
      checker.CheckBatch(q.data() + i * panda::kNumJoints, frames.data() + i * panda::kNumFrames,
                         m, 0.0, out.data() + i);
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

// The planner's table-plane test (core/planning/table_plane_scorer.h) of
// each configuration from its frames: every link's shape points against a
// plane at the base's height, the table 1 m x 1.6 m in front of it.
void BM_TablePlaneFromFrames(benchmark::State& state) {
  const int64_t n = state.range(0);
  const std::vector<Pose> frames = FramesOf(RandomConfigurations(n, 3));
  scn::planning::TablePlane plane;
  plane.min_x_B = 0.12;
  plane.max_x_B = 1.12;
  plane.min_y_B = -0.8;
  plane.max_y_B = 0.8;
  std::vector<uint32_t> below(n);
  for (auto _ : state) {
    for (int64_t i = 0; i < n; ++i)
      below[i] = scn::planning::LinksBelowTable(frames.data() + i * panda::kNumFrames, plane);
    benchmark::DoNotOptimize(below.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

BENCHMARK(BM_ForwardKinematics)->Arg(8000);
BENCHMARK(BM_TablePlaneFromFrames)->Arg(8000);
BENCHMARK(BM_SelfCollisionFromFrames)->Arg(8000);

}  // namespace

BENCHMARK_MAIN();
