// The learned checker's free-space skip: a pose it answers without the
// network is one whose every object point lies farther than the margin from
// every scene point in the volume; every other pose keeps the network's
// answer exactly; off by default.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/common/random.h"
#include "core/engine/learned_checker.h"
#include "core/engine/robot_checker.h"
#include "core/geometry/pose.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "scn_shipped_model.h"

namespace scn {
namespace {

constexpr double kMargin = 0.03;

// A table top at z = 0 over the front half of the volume and a 10 cm box on
// it; nothing over the rest, so both kinds of pose occur.
std::vector<float> Scene() {
  Rng rng(11);
  std::vector<float> pts;
  auto add = [&pts](double x, double y, double z) {
    pts.insert(pts.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  };
  for (int i = 0; i < 4000; ++i) add(rng.Uniform(-0.5, 0.0), rng.Uniform(-0.8, 0.8), 0.0);
  for (int i = 0; i < 1000; ++i)
    add(rng.Uniform(-0.3, -0.2), rng.Uniform(0.0, 0.1), rng.Uniform(0.0, 0.1));
  return pts;
}

// A rod 20 cm long, 2 cm thick: elongated, as robot links are.
std::vector<float> Rod() {
  Rng rng(12);
  std::vector<float> pts;
  for (int i = 0; i < 1024; ++i)
    pts.insert(pts.end(), {static_cast<float>(rng.Uniform(-0.1, 0.1)),
                           static_cast<float>(rng.Uniform(-0.01, 0.01)),
                           static_cast<float>(rng.Uniform(-0.01, 0.01))});
  return pts;
}

// n poses (rows of 12) over the model volume, uniform rotations.
std::vector<float> RandomPoses(int n, uint64_t seed, const Aabb& volume) {
  Rng rng(seed);
  std::vector<float> rows(12 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Vec3 t(rng.Uniform(volume.min.x(), volume.max.x()),
                 rng.Uniform(volume.min.y(), volume.max.y()),
                 rng.Uniform(volume.min.z(), volume.max.z()));
    PoseToRow12(MakePose(RandomRotation(rng), t), &rows[12 * static_cast<size_t>(i)]);
  }
  return rows;
}

// Smallest distance from the object at pose `row` to any scene point in the
// model volume.
double Clearance(const float* row, const std::vector<float>& object,
                 const std::vector<float>& scene, const Aabb& volume) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < object.size(); i += 3) {
    double x[3];
    for (int r = 0; r < 3; ++r)
      x[r] = row[3 * r] * object[i] + row[3 * r + 1] * object[i + 1] +
             row[3 * r + 2] * object[i + 2] + row[9 + r];
    for (size_t j = 0; j < scene.size(); j += 3) {
      const Vec3 p(scene[j], scene[j + 1], scene[j + 2]);
      if (!volume.Contains(p)) continue;
      best = std::min(best, (p - Vec3(x[0], x[1], x[2])).norm());
    }
  }
  return best;
}

std::unique_ptr<LearnedChecker> Load(double margin) {
  LearnedCheckerOptions o;
  o.threads = 2;
  o.free_space_margin = margin;
  auto c = LearnedChecker::Load(SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH, o);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

TEST(FreeSpaceSkipTest, SkipsOnlyPosesClearOfTheSceneAndKeepsEveryOtherAnswer) {
  const auto full = Load(-1), skipping = Load(kMargin);
  ASSERT_TRUE(full && skipping);
  EXPECT_LT(LearnedCheckerOptions{}.free_space_margin, 0) << "the skip is opt-in";
  const std::vector<float> scene = Scene(), rod = Rod();
  const Aabb volume = full->capabilities().volume_M;
  const int n = 300;
  const std::vector<float> poses = RandomPoses(n, 5, volume);
  std::vector<float> p_full(n), p_skip(n);
  std::vector<uint8_t> oov_full(n), oov_skip(n);
  for (const auto* c : {full.get(), skipping.get()}) {
    auto s = c->EncodeScene(scene.data(), scene.size() / 3);
    auto o = c->EncodeObject(rod.data(), rod.size() / 3);
    ASSERT_TRUE(s.ok() && o.ok());
    const bool f = c == full.get();
    ASSERT_TRUE(c->ScorePoses(**s, **o, poses.data(), n, f ? p_full.data() : p_skip.data(),
                              f ? oov_full.data() : oov_skip.data())
                    .ok());
  }
  // The object's points relative to its centroid are what the pose places.
  Vec3 c = Vec3::Zero();
  for (size_t i = 0; i < rod.size(); i += 3) c += Vec3(rod[i], rod[i + 1], rod[i + 2]);
  c /= rod.size() / 3;
  EXPECT_LT(c.norm(), 0.01);
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(oov_full[i], oov_skip[i]) << i;
    if (oov_full[i]) continue;
    if (p_skip[i] != p_full[i]) {
      ASSERT_EQ(p_skip[i], 0.0f) << "pose " << i << ": a changed answer must be a skip";
      EXPECT_GT(Clearance(&poses[12 * i], rod, scene, volume), kMargin) << "pose " << i;
    }
  }
  // Both kinds occurred: the checker counted what it skipped and scored.
  EXPECT_GT(skipping->free_space_skips(), 20);
  EXPECT_GT(skipping->network_poses(), 20);
  EXPECT_EQ(full->free_space_skips(), 0);
  // Every pose the skip answered is clear of the scene: checked directly on
  // a sample of them (rescored one by one, each alone).
  int checked = 0;
  for (int i = 0; i < n && checked < 40; ++i) {
    if (oov_full[i]) continue;
    const int64_t before = skipping->free_space_skips();
    auto s = skipping->EncodeScene(scene.data(), scene.size() / 3);
    auto o = skipping->EncodeObject(rod.data(), rod.size() / 3);
    float p;
    uint8_t oov;
    ASSERT_TRUE(skipping->ScorePoses(**s, **o, &poses[12 * i], 1, &p, &oov).ok());
    if (skipping->free_space_skips() == before) continue;
    EXPECT_EQ(p, 0.0f);
    EXPECT_GT(Clearance(&poses[12 * i], rod, scene, volume), kMargin) << "pose " << i;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(FreeSpaceSkipTest, RobotLinksFollowTheSameRule) {
  const auto full = Load(-1), skipping = Load(kMargin);
  ASSERT_TRUE(full && skipping);
  const std::vector<float> scene = Scene();
  Rng rng(9);
  const int Q = 200;
  std::vector<double> q(Q * panda::kNumJoints);
  for (int i = 0; i < Q; ++i)
    for (int j = 0; j < panda::kNumJoints; ++j)
      q[i * panda::kNumJoints + j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
  RobotResult r_full, r_skip;
  for (const LearnedChecker* c : {full.get(), skipping.get()}) {
    std::shared_ptr<const CollisionChecker> shared(c, [](const CollisionChecker*) {});
    auto robot = RobotCollisionChecker::Create(shared, panda::LinkCollisionModel::BuiltIn());
    ASSERT_TRUE(robot.ok()) << robot.status();
    auto s = c->EncodeScene(scene.data(), scene.size() / 3);
    ASSERT_TRUE(s.ok());
    RobotQuery query;
    query.joints = q.data();
    query.num_configs = Q;
    query.return_links = true;
    query.X_MB = Pose(Eigen::Translation3d(-0.55, 0.0, 0.0));
    ASSERT_TRUE((*robot)->Check(**s, query, c == full.get() ? &r_full : &r_skip).ok());
  }
  ASSERT_EQ(r_full.link_probabilities.size(), r_skip.link_probabilities.size());
  int changed = 0;
  for (size_t k = 0; k < r_full.link_probabilities.size(); ++k) {
    if (r_full.link_probabilities[k] == r_skip.link_probabilities[k]) continue;
    EXPECT_EQ(r_skip.link_probabilities[k], 0.0f) << k;
    ++changed;
  }
  EXPECT_GT(skipping->free_space_skips(), 0);
  EXPECT_GT(changed, 0);
}

TEST(FreeSpaceSkipTest, RefusesBadOptions) {
  for (double cell : {0.0, 1.0, std::nan("")}) {
    LearnedCheckerOptions o;
    o.free_space_margin = 0.03;
    o.free_space_cell = cell;
    EXPECT_FALSE(LearnedChecker::Load(SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH, o).ok()) << cell;
  }
  LearnedCheckerOptions o;
  o.free_space_margin = std::nan("");
  EXPECT_FALSE(LearnedChecker::Load(SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH, o).ok());
}

}  // namespace
}  // namespace scn
