// RobotCollisionChecker::CheckTrajectories against the configuration query
// on the same configurations: the learned checker and a baseline answer a
// trajectory query exactly as they answer its checks one by one, reduced.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "core/baselines/point_distance_checker.h"
#include "core/common/random.h"
#include "core/engine/learned_checker.h"
#include "core/engine/robot_checker.h"
#include "core/robot/ik.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "core/world/camera.h"
#include "core/world/renderer.h"
#include "core/world/scene.h"
#include "core/world/shapes.h"
#include "scn_shipped_model.h"

namespace scn {
namespace {

using panda::kNumJoints;

constexpr int kC = 4;  // checks per segment

// Rollouts in the query layout: starts and waypoints, float32.
struct Rollouts {
  std::vector<float> joints;
  std::vector<int32_t> counts;
  void Add(const std::vector<std::vector<double>>& rows) {
    for (const auto& q : rows)
      for (double v : q) joints.push_back(static_cast<float>(v));
    counts.push_back(static_cast<int32_t>(rows.size()) - 1);
  }
};

// The checks of `t`, interpolated here independently of the engine.
std::vector<double> Checks(const Rollouts& t) {
  std::vector<double> out;
  size_t row = 0;
  for (int32_t W : t.counts) {
    for (int32_t k = 0; k < W; ++k, ++row)
      for (int s = 1; s <= kC; ++s)
        for (int j = 0; j < kNumJoints; ++j) {
          const double a = t.joints[row * kNumJoints + j];
          const double b = t.joints[(row + 1) * kNumJoints + j];
          out.push_back(a + (static_cast<double>(s) / kC) * (b - a));
        }
    ++row;
  }
  return out;
}

class TrajectoryEquivalenceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    DepthRenderer renderer;
    renderer.AddMesh(MakeTableMesh(1.0, 1.6));
    TriangleMesh box = MakeBoxMesh(Vec3(0.16, 0.16, 0.20));
    for (int i = 0; i < box.vertices.rows(); ++i)
      box.vertices.row(i) += Eigen::RowVector3d(kBox.x(), kBox.y(), 0.10);
    renderer.AddMesh(box);
    const Camera camera = MakeCamera(0.0, 0.8, 1.75);
    PointCloud cloud = Deproject(renderer.Render(camera), camera);
    Rng rng(5);
    cloud_ = new PointCloud(SamplePoints(cloud, 16384, rng));
  }
  static void TearDownTestSuite() { delete cloud_; }

  static Pose X_MB() { return Pose(Eigen::Translation3d(-0.55, 0.0, 0.0)); }

  static std::vector<double> HandDownAt(const Vec3& p_M) {
    Pose X_MT = Pose::Identity();
    X_MT.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    X_MT.translation() = p_M;
    auto ik = panda::SolveIk(X_MB().inverse() * X_MT,
                             panda::JointVector(panda::kInitialConfiguration));
    EXPECT_TRUE(ik.ok()) << ik.status();
    if (!ik.ok()) return std::vector<double>(kNumJoints, 0.0);
    return std::vector<double>(ik->q.data(), ik->q.data() + kNumJoints);
  }

  // Rollouts that reach down into the box (scene collisions part-way),
  // stay above the table (free), wander at random (self-collisions and
  // limits), and one without waypoints.
  static Rollouts MakeRollouts() {
    Rollouts t;
    const std::vector<double> above = HandDownAt(Vec3(kBox.x(), kBox.y(), 0.45));
    const std::vector<double> inside = HandDownAt(Vec3(kBox.x(), kBox.y(), 0.10));
    const std::vector<double> free = HandDownAt(Vec3(0.0, -0.35, 0.30));
    for (int W : {3, 6, 9}) {
      std::vector<std::vector<double>> rows;
      for (int k = 0; k <= W; ++k) {
        std::vector<double> q(kNumJoints);
        for (int j = 0; j < kNumJoints; ++j)
          q[j] = above[j] + (static_cast<double>(k) / W) * (inside[j] - above[j]);
        rows.push_back(q);
      }
      t.Add(rows);
    }
    t.Add({above, free, above});
    t.Add({free});  // no waypoints, no checks
    Rng rng(17);
    for (int r = 0; r < 12; ++r) {
      std::vector<std::vector<double>> rows;
      for (int k = 0; k <= 5; ++k) {
        std::vector<double> q(kNumJoints);
        for (int j = 0; j < kNumJoints; ++j)  // a little past the limits at times
          q[j] = rng.Uniform(panda::kLowerLimits[j] - 0.05, panda::kUpperLimits[j] + 0.05);
        rows.push_back(q);
      }
      t.Add(rows);
    }
    return t;
  }

  // The trajectory answer and the configuration query's, reduced here, on
  // the same configurations; returns how many rollouts each cause ended.
  static std::vector<int> ExpectSameAnswers(std::shared_ptr<const CollisionChecker> checker) {
    auto robot = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(), 256);
    EXPECT_TRUE(robot.ok()) << robot.status();
    if (!robot.ok()) return {};
    auto scene = checker->EncodeScene(cloud_->data(), cloud_->rows());
    EXPECT_TRUE(scene.ok()) << scene.status();
    if (!scene.ok()) return {};
    const Rollouts t = MakeRollouts();
    const float threshold = static_cast<float>(checker->capabilities().default_threshold);

    TrajectoryQuery tq;
    tq.joints = t.joints.data();
    tq.waypoint_counts = t.counts.data();
    tq.num_rollouts = static_cast<int64_t>(t.counts.size());
    tq.checks_per_segment = kC;
    tq.opening = 0.04;
    tq.threshold = threshold;
    tq.return_step_probabilities = true;
    tq.X_MB = X_MB();
    TrajectoryResult traj;
    absl::Status st = (*robot)->CheckTrajectories(**scene, tq, &traj);
    EXPECT_TRUE(st.ok()) << st;

    const std::vector<double> checks = Checks(t);
    RobotQuery cq;
    cq.joints = checks.data();
    cq.num_configs = static_cast<int64_t>(checks.size()) / kNumJoints;
    const double opening = 0.04;
    cq.openings = &opening;
    cq.num_openings = 1;
    cq.X_MB = X_MB();
    RobotResult each;
    st = (*robot)->Check(**scene, cq, &each);
    EXPECT_TRUE(st.ok()) << st;

    std::vector<int> causes(4, 0);
    EXPECT_EQ(traj.first_collision.size(), t.counts.size());
    size_t row = 0, step = 0;
    int64_t total = 0;
    for (size_t r = 0; r < t.counts.size(); ++r) {
      const int n = t.counts[r] * kC;
      total += n;
      int first = -1;
      CollisionCause cause = CollisionCause::kNone;
      float max_p = 0.f;
      for (int k = 0; k < n && first < 0; ++k) {
        const size_t i = row + k;
        if (each.probabilities[i] > threshold)
          cause = CollisionCause::kScene;
        else if (each.self_collision[i])
          cause = CollisionCause::kSelf;
        else if (!each.within_limits[i])
          cause = CollisionCause::kLimits;
        if (cause != CollisionCause::kNone)
          first = k;
        else
          max_p = std::max(max_p, each.probabilities[i]);
      }
      EXPECT_EQ(traj.first_collision[r], first) << "rollout " << r;
      EXPECT_EQ(traj.cause[r], static_cast<uint8_t>(cause)) << "rollout " << r;
      EXPECT_NEAR(traj.max_probability[r], max_p, 1e-6) << "rollout " << r;
      const int scored = first >= 0 ? first + 1 : n;
      for (int k = 0; k < scored; ++k, ++step) {
        if (step >= traj.step_probabilities.size()) {
          ADD_FAILURE() << "too few step probabilities";
          return causes;
        }
        EXPECT_NEAR(traj.step_probabilities[step], each.probabilities[row + k], 1e-6)
            << "rollout " << r << " check " << k;
      }
      ++causes[static_cast<int>(cause)];
      row += n;
    }
    EXPECT_EQ(step, traj.step_probabilities.size());
    // Cut at first collisions: fewer checks scored than the rollouts hold.
    EXPECT_LT(traj.checks_scored, total);
    return causes;
  }

  static inline const Vec3 kBox{0.05, 0.25, 0.0};
  static inline PointCloud* cloud_ = nullptr;
};

TEST_F(TrajectoryEquivalenceTest, LearnedCheckerAnswersAsTheConfigurationQuery) {
  auto learned = LearnedChecker::Load(SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH);
  ASSERT_TRUE(learned.ok()) << learned.status();
  const std::vector<int> causes = ExpectSameAnswers(*std::move(learned));
  ASSERT_EQ(causes.size(), 4u);
  // The scene fixture really exercises the rule: the box stops the rollouts
  // that reach into it, and the random ones hit self-collisions or limits.
  EXPECT_GT(causes[static_cast<int>(CollisionCause::kScene)], 0);
  EXPECT_GT(causes[static_cast<int>(CollisionCause::kNone)], 0);
  EXPECT_GT(causes[static_cast<int>(CollisionCause::kSelf)] +
                causes[static_cast<int>(CollisionCause::kLimits)],
            0);
}

TEST_F(TrajectoryEquivalenceTest, BaselineAnswersAsTheConfigurationQuery) {
  auto baseline = baselines::PointDistanceChecker::Create({});
  ASSERT_TRUE(baseline.ok()) << baseline.status();
  const std::vector<int> causes =
      ExpectSameAnswers(std::shared_ptr<const CollisionChecker>(*std::move(baseline)));
  ASSERT_EQ(causes.size(), 4u);
  EXPECT_GT(causes[static_cast<int>(CollisionCause::kScene)], 0);
}

TEST_F(TrajectoryEquivalenceTest, BadQueriesAreRejectedAndLeaveResultUnchanged) {
  auto baseline = baselines::PointDistanceChecker::Create({});
  ASSERT_TRUE(baseline.ok());
  std::shared_ptr<const CollisionChecker> checker(*std::move(baseline));
  auto robot = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(), 64);
  ASSERT_TRUE(robot.ok());
  auto scene = checker->EncodeScene(cloud_->data(), cloud_->rows());
  ASSERT_TRUE(scene.ok());
  Rollouts t = MakeRollouts();
  auto good = [&] {
    TrajectoryQuery q;
    q.joints = t.joints.data();
    q.waypoint_counts = t.counts.data();
    q.num_rollouts = static_cast<int64_t>(t.counts.size());
    q.checks_per_segment = kC;
    return q;
  };
  TrajectoryResult result;
  result.first_collision = {42};
  auto expect_invalid = [&](const TrajectoryQuery& q, const char* what) {
    absl::Status st = (*robot)->CheckTrajectories(**scene, q, &result);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << what << ": " << st;
    EXPECT_EQ(result.first_collision, std::vector<int32_t>{42}) << what;
  };
  TrajectoryQuery q = good();
  q.checks_per_segment = 0;
  expect_invalid(q, "no checks per segment");
  q = good();
  q.num_rollouts = -1;
  expect_invalid(q, "negative rollouts");
  q = good();
  q.opening = 0.2;
  expect_invalid(q, "opening");
  q = good();
  q.threshold = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(q, "threshold");
  q = good();
  q.waypoint_counts = nullptr;
  expect_invalid(q, "no counts");
  std::vector<int32_t> counts = t.counts;
  counts[1] = -2;
  q = good();
  q.waypoint_counts = counts.data();
  expect_invalid(q, "negative waypoints");
  t.joints[3 * kNumJoints + 2] = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(good(), "NaN joint");
}

}  // namespace
}  // namespace scn
