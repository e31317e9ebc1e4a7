// The planner's scorer (client/service_scorer.h) over the client's own ring
// of three real scn_server replicas on loopback: the scene and the held
// object are uploaded to the replica the route key maps to, robot and pose
// queries are answered there; when that replica is killed the next queries
// move to the next replica on the ring, which is given the clouds again by
// the ReplicatedClient (not the scorer), and answer with the same
// probabilities (point-distance: exact and deterministic on every replica).
#include <gtest/gtest.h>

#include <csignal>
#include <memory>
#include <string>
#include <vector>

#include "client/replicated_client.h"
#include "client/service_scorer.h"
#include "core/geometry/pose.h"
#include "core/geometry/pose_rows.h"
#include "tests/client/scorer_scene.h"
#include "tests/scaleout/replicas.h"

namespace scn::client {
namespace {

using namespace scaleout_testing;

using scorer_testing::ObjectCloud_O;
using scorer_testing::SceneCloud_B;

// X_BO rows: on the cube, beside it, above the table.
std::vector<float> ObjectPoses_B() {
  std::vector<float> poses;
  for (const Vec3& t : {Vec3(0.5, 0.1, 0.05), Vec3(0.5, -0.2, 0.05), Vec3(0.3, 0.0, 0.2)}) {
    float row[12];
    PoseToRow12(MakePose(Mat3::Identity(), t), row);
    poses.insert(poses.end(), row, row + 12);
  }
  return poses;
}

struct Answers {
  RobotResult robot;
  std::vector<float> poses;
  std::vector<uint8_t> out_of_volume;
};

TEST(ScorerOverTheRing, FailsOverAndAnswersTheSameAfterTheKeysReplicaIsKilled) {
  std::vector<std::unique_ptr<Replica>> replicas;
  std::vector<std::string> targets;
  for (int i = 0; i < 3; ++i) {
    // --robot after the helper's --no-robot (the last one wins): the scorer
    // asks robot queries. 64 points a link keep them cheap on two cores.
    replicas.push_back(std::make_unique<Replica>(
        "replica-" + std::to_string(i),
        std::vector<std::string>{"--robot", "--robot-points-per-link", "64"}));
    ASSERT_TRUE(replicas.back()->ok()) << replicas.back()->log();
    targets.push_back(replicas.back()->target());
  }
  ReplicatedClientOptions o;
  o.replicas = targets;
  o.client.route_key = "planner-ring";
  o.client.deadline = std::chrono::milliseconds(10000);
  o.client.max_attempts = 2;
  o.client.initial_backoff = std::chrono::milliseconds(20);
  o.replica_down_for = std::chrono::milliseconds(30000);  // the killed one stays out
  auto service = ReplicatedClient::Create(o);
  ASSERT_TRUE(service.ok()) << service.status();

  ServiceScorerOptions so;
  so.X_BM = Pose(Eigen::Translation3d(0.55, 0.0, 0.0));
  auto scorer = ServiceScorer::Create(service->get(), so);
  ASSERT_TRUE(scorer.ok()) << scorer.status();
  const std::vector<float> scene = SceneCloud_B();
  const std::vector<float> object = ObjectCloud_O();
  ASSERT_TRUE((*scorer)->SetScene(scene.data(), scene.size() / 3).ok());
  auto held = (*scorer)->AddObject(object.data(), object.size() / 3);
  ASSERT_TRUE(held.ok()) << held.status();

  const int n = 40;
  const std::vector<double> q = scorer_testing::ReadyConfigurations(n);
  const double opening = 0.04;
  planning::ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = n;
  query.openings = &opening;
  query.num_openings = 1;
  query.held = *held;
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
  const std::vector<float> poses = ObjectPoses_B();
  const int64_t m = static_cast<int64_t>(poses.size() / 12);
  auto answer = [&](Answers* a) {
    ASSERT_TRUE((*scorer)->ScoreConfigurations(query, &a->robot).ok());
    a->poses.resize(m);
    a->out_of_volume.resize(m);
    ASSERT_TRUE(
        (*scorer)
            ->ScoreObjectPoses(*held, poses.data(), m, a->poses.data(), a->out_of_volume.data())
            .ok());
  };
  Answers before;
  ASSERT_NO_FATAL_FAILURE(answer(&before));
  ASSERT_EQ(before.robot.probabilities.size(), static_cast<size_t>(n));
  int colliding = 0;
  for (float p : before.robot.probabilities) colliding += p > (*scorer)->threshold();
  EXPECT_GT(colliding, 0);  // informative: some configurations collide, some not
  EXPECT_LT(colliding, n);
  EXPECT_GT(before.poses[0], 0.5f);  // on the cube
  EXPECT_LT(before.poses[1], 0.5f);  // beside it

  // The replica the key maps to answered; kill it (no drain: a crash).
  auto info = (*service)->GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  const std::string victim = info->replica_name;
  const std::string victim_target = (*service)->CurrentTarget();
  Replica* killed = nullptr;
  for (auto& r : replicas)
    if (r->name() == victim) killed = r.get();
  ASSERT_NE(killed, nullptr) << victim;
  EXPECT_EQ(killed->target(), victim_target);
  EXPECT_EQ((*scorer)->stats().reuploads, 0);
  killed->process().Kill();

  Answers after;
  ASSERT_NO_FATAL_FAILURE(answer(&after));
  EXPECT_EQ(after.robot.probabilities, before.robot.probabilities);
  EXPECT_EQ(after.robot.out_of_volume, before.robot.out_of_volume);
  EXPECT_EQ(after.robot.self_collision, before.robot.self_collision);
  EXPECT_EQ(after.poses, before.poses);
  EXPECT_EQ(after.out_of_volume, before.out_of_volume);

  // The key moved on the ring; the service, not the scorer, uploaded the
  // scene and the held object again, once each.
  EXPECT_NE((*service)->CurrentTarget(), victim_target);
  auto moved = (*service)->GetServerInfo();
  ASSERT_TRUE(moved.ok()) << moved.status();
  EXPECT_NE(moved->replica_name, victim);
  EXPECT_GE((*service)->stats().failovers, 1);
  EXPECT_EQ((*service)->stats().reuploads, 2);
  EXPECT_EQ((*scorer)->stats().reuploads, 2);
  EXPECT_EQ((*scorer)->stats().scene_uploads, 1);
  EXPECT_EQ((*scorer)->stats().object_uploads, 1);
  EXPECT_TRUE((*scorer)->ReleaseObject(*held).ok());
}

}  // namespace
}  // namespace scn::client
