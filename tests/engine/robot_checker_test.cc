#include "core/engine/robot_checker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/common/random.h"
#include "core/engine/learned_checker.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"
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
using panda::kNumLearnedLinks;

// Test double: a pose's probability is its translation's z (clamped to
// [0, 1]); poses with z above 0.5 are out of volume. Enough to check that
// the adapter places links where forward kinematics says and reduces them
// correctly.
class HeightChecker : public CollisionChecker {
 public:
  CheckerCapabilities capabilities() const override {
    CheckerCapabilities c;
    c.name = "height";
    return c;
  }

 protected:
  struct Enc : SceneEncoding, ObjectEncoding {
    size_t bytes() const override { return 1; }
  };
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float*,
                                                                      int64_t) const override {
    return std::make_shared<Enc>();
  }
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float*,
                                                                        int64_t) const override {
    return std::make_shared<Enc>();
  }
  absl::Status DoScorePoses(const SceneEncoding&, const ObjectEncoding&, const float* poses,
                            int64_t n, float* p, uint8_t* oov) const override {
    for (int64_t i = 0; i < n; ++i) {
      const float z = poses[12 * i + 11];
      oov[i] = z > 0.5f;
      p[i] = oov[i] ? 0.f : std::clamp(z, 0.f, 1.f);
    }
    return absl::OkStatus();
  }
};

std::unique_ptr<RobotCollisionChecker> MakeRobot(std::shared_ptr<const CollisionChecker> c,
                                                 int points = 64) {
  auto robot = RobotCollisionChecker::Create(std::move(c), panda::LinkCollisionModel::BuiltIn(),
                                             points);
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? *std::move(robot) : nullptr;
}

std::vector<double> RandomConfigs(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> q(n * kNumJoints);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < kNumJoints; ++j)
      q[i * kNumJoints + j] =
          rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
  return q;
}

TEST(RobotCheckerTest, LinkPosesFollowForwardKinematics) {
  auto checker = std::make_shared<HeightChecker>();
  auto robot = MakeRobot(checker);
  ASSERT_TRUE(robot);
  auto object = checker->EncodeObject(std::vector<float>{0, 0, 0}.data(), 1);
  ASSERT_TRUE(object.ok());
  const int Q = 5;
  std::vector<double> q = RandomConfigs(Q, 3);
  RobotQuery query;
  query.joints = q.data();
  query.num_configs = Q;
  query.X_MB = Pose(Eigen::Translation3d(-0.7, 0.1, 0.02) * Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  query.attached = object->get();
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
  const int L = robot->NumLinks(query);
  ASSERT_EQ(L, kNumLearnedLinks + 1);
  std::vector<float> poses(Q * L * 12);
  robot->LinkPoses(query, poses.data());
  for (int c = 0; c < Q; ++c) {
    panda::JointVector jv = Eigen::Map<const panda::JointVector>(q.data() + c * kNumJoints);
    const auto X_BF = panda::ForwardKinematics(jv, panda::kMaxOpening);
    for (int l = 0; l < L; ++l) {
      const Pose X_ML =
          l < kNumLearnedLinks
              ? query.X_MB * X_BF[panda::LinkFrameIndex(panda::kLearnedLinks[l])]
              : query.X_MB * X_BF[static_cast<int>(panda::Frame::kHand)] * query.X_HO;
      const Pose got = PoseFromRow12(poses.data() + 12 * (c * L + l));
      EXPECT_LT((got.matrix() - X_ML.matrix()).cwiseAbs().maxCoeff(), 1e-5) << c << " " << l;
    }
  }
}

TEST(RobotCheckerTest, CheckReducesOverLinksInVolume) {
  auto checker = std::make_shared<HeightChecker>();
  auto robot = MakeRobot(checker);
  ASSERT_TRUE(robot);
  auto scene = checker->EncodeScene(std::vector<float>{0, 0, 0}.data(), 1);
  ASSERT_TRUE(scene.ok());
  const int Q = 64;
  std::vector<double> q = RandomConfigs(Q, 11);
  RobotQuery query;
  query.joints = q.data();
  query.num_configs = Q;
  query.return_links = true;
  RobotResult r;
  ASSERT_TRUE(robot->Check(**scene, query, &r).ok());
  ASSERT_EQ(r.num_links, kNumLearnedLinks);
  ASSERT_EQ(r.probabilities.size(), static_cast<size_t>(Q));
  std::vector<float> poses(Q * kNumLearnedLinks * 12);
  robot->LinkPoses(query, poses.data());
  int some_out = 0;
  for (int c = 0; c < Q; ++c) {
    float expect = 0.f;
    bool any_in = false;
    for (int l = 0; l < kNumLearnedLinks; ++l) {
      const float z = poses[12 * (c * kNumLearnedLinks + l) + 11];
      const bool out = z > 0.5f;
      some_out += out;
      EXPECT_EQ(r.link_out_of_volume[c * kNumLearnedLinks + l], out ? 1 : 0);
      if (!out) {
        any_in = true;
        expect = std::max(expect, std::clamp(z, 0.f, 1.f));
      }
    }
    EXPECT_FLOAT_EQ(r.probabilities[c], expect);
    EXPECT_EQ(r.out_of_volume[c], any_in ? 0 : 1);
    EXPECT_EQ(r.within_limits[c], 1);
  }
  EXPECT_GT(some_out, 0);  // the reduction really skipped some links
}

TEST(RobotCheckerTest, SelfCollisionAndLimitsAreReported) {
  auto checker = std::make_shared<HeightChecker>();
  auto robot = MakeRobot(checker);
  ASSERT_TRUE(robot);
  auto scene = checker->EncodeScene(std::vector<float>{0, 0, 0}.data(), 1);
  ASSERT_TRUE(scene.ok());
  // Free: the reference's initial configuration. Folded: elbow fully bent
  // with the wrist turned back onto the upper arm. Out of limits: joint 4
  // above its upper limit of -0.0698.
  std::vector<double> q = {-1.2215, -1.5416, -0.3666, -2.2358, 0.5335, 1.0491, -0.1469,  //
                           0.0,     1.7,     0.0,     -3.0,    0.0,    3.7,    0.0,      //
                           0.0,     0.0,     0.0,     0.5,     0.0,    1.5,    0.0};
  RobotQuery query;
  query.joints = q.data();
  query.num_configs = 3;
  RobotResult r;
  ASSERT_TRUE(robot->Check(**scene, query, &r).ok());
  EXPECT_EQ(r.self_collision[0], 0);
  EXPECT_EQ(r.within_limits[0], 1);
  EXPECT_EQ(r.self_collision[1], 1);
  EXPECT_EQ(r.within_limits[2], 0);
}

TEST(RobotCheckerTest, BadQueriesAreRejectedAndLeaveResultUnchanged) {
  auto checker = std::make_shared<HeightChecker>();
  auto robot = MakeRobot(checker);
  ASSERT_TRUE(robot);
  auto scene = checker->EncodeScene(std::vector<float>{0, 0, 0}.data(), 1);
  ASSERT_TRUE(scene.ok());
  std::vector<double> q(2 * kNumJoints, 0.0);
  RobotResult r;
  r.probabilities = {42.f};
  RobotQuery query;
  query.joints = q.data();
  query.num_configs = 2;

  q[kNumJoints + 3] = std::numeric_limits<double>::quiet_NaN();
  absl::Status st = robot->Check(**scene, query, &r);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("configuration 1: joint 4"), std::string::npos) << st;
  q[kNumJoints + 3] = -1.0;

  const double wide = 0.2;
  query.openings = &wide;
  query.num_openings = 1;
  st = robot->Check(**scene, query, &r);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("finger opening"), std::string::npos) << st;
  query.num_openings = 3;  // neither 0, 1 nor Q
  EXPECT_EQ(robot->Check(**scene, query, &r).code(), absl::StatusCode::kInvalidArgument);
  query.num_openings = 0;

  query.X_MB.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(robot->Check(**scene, query, &r).code(), absl::StatusCode::kInvalidArgument);
  ASSERT_EQ(r.probabilities.size(), 1u);
  EXPECT_EQ(r.probabilities[0], 42.f);

  EXPECT_EQ(RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(), 0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

// The shipped learned model on a rendered table with one box: an arm whose
// hand hangs well clear of everything is free; the same arm with its hand
// pushed into the box collides.
class LearnedRobotTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto learned = LearnedChecker::Load(SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH);
    ASSERT_TRUE(learned.ok()) << learned.status();
    checker_ = new std::shared_ptr<const CollisionChecker>(*std::move(learned));
    auto robot = RobotCollisionChecker::Create(*checker_, panda::LinkCollisionModel::BuiltIn());
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = robot->release();

    // Table top at z = 0 and a 16 x 16 x 20 cm box, rendered from a
    // dataset-like camera.
    DepthRenderer renderer;
    renderer.AddMesh(MakeTableMesh(1.0, 1.6));
    TriangleMesh box = MakeBoxMesh(Vec3(0.16, 0.16, 0.20));
    for (int i = 0; i < box.vertices.rows(); ++i)
      box.vertices.row(i) += Eigen::RowVector3d(kBox.x(), kBox.y(), 0.10);
    renderer.AddMesh(box);
    const Camera camera = MakeCamera(0.0, 0.8, 1.75);
    PointCloud cloud = Deproject(renderer.Render(camera), camera);
    Rng rng(5);
    cloud = SamplePoints(cloud, 32768, rng);
    auto scene = (*checker_)->EncodeScene(cloud.data(), cloud.rows());
    ASSERT_TRUE(scene.ok()) << scene.status();
    scene_ = new std::shared_ptr<const SceneEncoding>(*std::move(scene));
  }
  static void TearDownTestSuite() {
    delete robot_;
    delete scene_;
    delete checker_;
  }

  // Configuration whose TCP points straight down at p_M, robot base at the
  // table's -x edge.
  static std::vector<double> HandDownAt(const Vec3& p_M) {
    Mat3 R;
    R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    Pose X_MT = Pose::Identity();
    X_MT.linear() = R;
    X_MT.translation() = p_M;
    const Pose X_BT = X_MB().inverse() * X_MT;
    const panda::JointVector seed(panda::kInitialConfiguration);
    auto ik = panda::SolveIk(X_BT, seed);
    EXPECT_TRUE(ik.ok()) << ik.status();
    if (!ik.ok()) return {};
    return std::vector<double>(ik->q.data(), ik->q.data() + kNumJoints);
  }
  static Pose X_MB() { return Pose(Eigen::Translation3d(-0.55, 0.0, 0.0)); }

  static RobotResult Query(std::vector<double> q) {
    RobotQuery query;
    query.joints = q.data();
    query.num_configs = 1;
    query.X_MB = X_MB();
    query.return_links = true;
    RobotResult r;
    absl::Status st = robot_->Check(**scene_, query, &r);
    EXPECT_TRUE(st.ok()) << st;
    return r;
  }

  static inline const Vec3 kBox{0.05, 0.25, 0.0};
  static inline std::shared_ptr<const CollisionChecker>* checker_ = nullptr;
  static inline RobotCollisionChecker* robot_ = nullptr;
  static inline std::shared_ptr<const SceneEncoding>* scene_ = nullptr;
};

TEST_F(LearnedRobotTest, HandFarFromObstaclesIsFree) {
  const std::vector<double> q = HandDownAt(Vec3(0.0, -0.35, 0.16));
  ASSERT_EQ(q.size(), static_cast<size_t>(kNumJoints));
  const RobotResult r = Query(q);
  ASSERT_EQ(r.out_of_volume[0], 0);  // the hand and fingers are scored
  const double threshold = robot_->checker().capabilities().default_threshold;
  RecordProperty("probability", std::to_string(r.probabilities[0]));
  EXPECT_LT(r.probabilities[0], threshold);
  EXPECT_EQ(r.self_collision[0], 0);
}

TEST_F(LearnedRobotTest, HandInsideBoxCollides) {
  const std::vector<double> q = HandDownAt(Vec3(kBox.x(), kBox.y(), 0.10));
  ASSERT_EQ(q.size(), static_cast<size_t>(kNumJoints));
  const RobotResult r = Query(q);
  ASSERT_EQ(r.out_of_volume[0], 0);
  const double threshold = robot_->checker().capabilities().default_threshold;
  RecordProperty("probability", std::to_string(r.probabilities[0]));
  EXPECT_GT(r.probabilities[0], threshold);
  // The fingers are inside the box: they are what collides.
  const int left = kNumLearnedLinks - 2;
  EXPECT_GT(r.link_probabilities[left], threshold);
}

}  // namespace
}  // namespace scn
