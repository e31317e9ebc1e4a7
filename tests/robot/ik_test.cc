#include "core/robot/ik.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/common/random.h"
#include "core/robot/kinematics.h"

namespace scn::panda {
namespace {

JointVector RandomConfiguration(Rng& rng) {
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(kLowerLimits[i], kUpperLimits[i]);
  return q;
}

double RotationAngle(const Mat3& R) {
  return std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0));
}

// FK -> IK -> FK on 1,000 random reachable poses, seeded by the reference's
// initial configuration (far from most targets).
TEST(IkTest, RoundTripOnRandomReachablePoses) {
  Rng rng(2024);
  const JointVector seed = Eigen::Map<const JointVector>(kInitialConfiguration);
  const int n = 1000;
  int ok = 0;
  std::vector<double> times_us;
  double worst_p = 0, worst_r = 0;
  for (int k = 0; k < n; ++k) {
    const Pose target = TcpPose(RandomConfiguration(rng));
    const auto t0 = std::chrono::steady_clock::now();
    const auto solution = SolveIk(target, seed);
    times_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (!solution.ok()) {
      EXPECT_EQ(solution.status().code(), absl::StatusCode::kNotFound);
      continue;
    }
    ++ok;
    ASSERT_TRUE(WithinLimits(solution->q));
    const Pose X = TcpPose(solution->q);
    const double e_p = (X.translation() - target.translation()).norm();
    const double e_r = RotationAngle(X.linear() * target.linear().transpose());
    worst_p = std::max(worst_p, e_p);
    worst_r = std::max(worst_r, e_r);
    EXPECT_LT(e_p, 1e-3);
    EXPECT_LT(e_r, 1e-3);
  }
  std::nth_element(times_us.begin(), times_us.begin() + n / 2, times_us.end());
  std::printf("IK: %d / %d solved, median %.1f us, worst errors %.2e m %.2e rad\n", ok, n,
              times_us[n / 2], worst_p, worst_r);
  EXPECT_GE(ok, 990);
}

TEST(IkTest, SeedAtSolutionReturnsSeed) {
  Rng rng(9);
  for (int k = 0; k < 20; ++k) {
    const JointVector q = RandomConfiguration(rng);
    const auto solution = SolveIk(TcpPose(q), q);
    ASSERT_TRUE(solution.ok());
    EXPECT_LT((solution->q - q).norm(), 1e-9);
    EXPECT_EQ(solution->attempts, 1);
  }
}

TEST(IkTest, NearbySeedGivesNearbySolution) {
  Rng rng(10);
  for (int k = 0; k < 50; ++k) {
    const JointVector q = RandomConfiguration(rng);
    JointVector seed = q;
    for (int i = 0; i < kNumJoints; ++i) seed[i] += rng.Uniform(-0.05, 0.05);
    const auto solution = SolveIk(TcpPose(q), seed);
    ASSERT_TRUE(solution.ok());
    EXPECT_LT((solution->q - seed).norm(), 0.5);
  }
}

TEST(IkTest, UnreachableIsNotFound) {
  Pose far = Pose::Identity();
  far.translation() = Vec3(1.5, 0, 0.3);
  IkOptions options;
  options.max_restarts = 20;
  const auto solution = SolveIk(far, JointVector::Zero(), options);
  ASSERT_FALSE(solution.ok());
  EXPECT_EQ(solution.status().code(), absl::StatusCode::kNotFound);
}

TEST(IkTest, RejectsBadInput) {
  Pose bad = Pose::Identity();
  bad.linear() *= 2.0;
  EXPECT_EQ(SolveIk(bad, JointVector::Zero()).status().code(), absl::StatusCode::kInvalidArgument);
  Pose nan = Pose::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_EQ(SolveIk(nan, JointVector::Zero()).status().code(), absl::StatusCode::kInvalidArgument);
  JointVector seed = JointVector::Zero();
  seed[2] = INFINITY;
  EXPECT_EQ(SolveIk(Pose::Identity(), seed).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(IkTest, Deterministic) {
  Rng rng(12);
  const JointVector seed = Eigen::Map<const JointVector>(kInitialConfiguration);
  for (int k = 0; k < 20; ++k) {
    const Pose target = TcpPose(RandomConfiguration(rng));
    const auto a = SolveIk(target, seed), b = SolveIk(target, seed);
    ASSERT_EQ(a.ok(), b.ok());
    if (a.ok()) {
      EXPECT_EQ(a->q, b->q);
    }
  }
}

}  // namespace
}  // namespace scn::panda
