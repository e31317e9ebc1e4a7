// Every cloud checker of the catalogue served side by side by one server
// (as `scn_server --checkers learned,mc-sdf-scene,mc-fcl,point-distance,...`):
// uploads are encoded per checker, and each answers object-pose and
// robot-configuration queries on the hand-made scene (a 10 cm box on the
// table, a 4 cm cube): sunk into the box top collides, 5 cm above is free.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "client/collision_client.h"
#include "core/checkers/catalogue.h"
#include "core/robot/ik.h"
#include "scn_shipped_model.h"
#include "server/service.h"
#include "tests/baselines/test_scene.h"

namespace scn::service {
namespace {

using namespace std::chrono_literals;
using baselines::testing::At;
using baselines::testing::GetTestScene;

const std::string kModel = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;

// The Panda on the table 45 cm from the box with its TCP pointing down at
// the box centre, `height` above the table.
std::vector<double> ReachOverBox(const Pose& X_WB, double height) {
  Pose X_WT = Pose::Identity();
  X_WT.linear() = Vec3(1, -1, -1).asDiagonal();  // tool z down
  X_WT.translation() = Vec3(0, 0, height);
  panda::JointVector seed;
  seed << 0, -0.3, 0, -2.2, 0, 1.9, 0.785;
  auto ik = panda::SolveIk(X_WB.inverse() * X_WT, seed);
  EXPECT_TRUE(ik.ok()) << ik.status();
  if (!ik.ok()) return {};
  return std::vector<double>(ik->q.data(), ik->q.data() + 7);
}

TEST(ServedCheckers, EveryCheckerAnswersPoseAndRobotQueriesOnTheBoxScene) {
  std::vector<std::string> names = {"mc-sdf-scene", "mc-fcl", "point-distance", "mc-fcl-tuned",
                                    "mc-sdf-object"};
  ServerConfig c;
  if (std::filesystem::exists(kModel)) {
    names.insert(names.begin(), "learned");
    c.model_path = kModel;
  }
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "";
  c.checkers = names;
  c.log_requests = false;
  c.drain_grace_ms = 0;
  c.workers = 1;
  c.robot_points_per_link = 256;
  auto server = CollisionServer::Start(c, checkers::BuiltinCheckers());
  ASSERT_TRUE(server.ok()) << server.status();
  client::ClientOptions co;
  co.deadline = 60s;
  client::CollisionClient client((*server)->InProcessChannel(), co);

  auto info = client.GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  ASSERT_EQ(info->checkers.size(), names.size());
  for (const auto& ci : info->checkers) {
    EXPECT_TRUE(ci.robot_queries) << ci.name;
    EXPECT_FALSE(ci.description.empty()) << ci.name;
    // The catalogue's parameters, with the values used, reach ServerInfo.
    for (const auto& p : (**checkers::BuiltinCheckers().Info(ci.name)).params)
      EXPECT_EQ(ci.metadata.count("param." + p.name), 1u) << ci.name << " " << p.name;
    if (ci.name == "learned") {
      EXPECT_TRUE(ci.probabilistic);
      auto it = ci.metadata.find("precisions");
      ASSERT_NE(it, ci.metadata.end());
      EXPECT_EQ(it->second, "auto,float32,bf16,bf16-full");
    }
  }

  const auto& ts = GetTestScene();
  const std::vector<Pose> poses = {At(0, 0, 0.1), At(0.02, -0.01, 0.09, 0.5), At(0, 0, 0.17),
                                   At(0.7, 0, 0.1)};
  const std::vector<int> expect = {1, 1, 0, -1};  // collides, free, out of volume
  std::vector<float> rows(12 * poses.size());
  for (size_t i = 0; i < poses.size(); ++i) PoseToRow12(poses[i], rows.data() + 12 * i);

  Pose X_WB = Pose::Identity();
  X_WB.translation() = Vec3(-0.45, 0, 0);
  const std::vector<double> q_in = ReachOverBox(X_WB, 0.08);   // fingers through the box top
  const std::vector<double> q_out = ReachOverBox(X_WB, 0.20);  // fingertips 5+ cm above it
  ASSERT_EQ(q_in.size(), 7u);
  ASSERT_EQ(q_out.size(), 7u);

  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    auto scene = client.UploadScene(ts.scene_cloud_M.data(), ts.scene_cloud_M.rows(), nullptr, name);
    auto object = client.UploadObject(ts.object_cloud_O.data(), ts.object_cloud_O.rows(), name);
    ASSERT_TRUE(scene.ok() && object.ok()) << scene.status() << object.status();
    auto r = client.QueryPoses(scene->id, object->id, rows.data(), poses.size());
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->probabilities.size(), poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      EXPECT_EQ(r->out_of_volume[i], expect[i] < 0) << "pose " << i;
      if (expect[i] < 0) continue;
      if (name == "learned" && expect[i] == 1) {
        // Judged on order on this hand-made scene, as in
        // CheckerCatalogue.EveryCloudCheckerAnswersTheBoxScene (why there).
        EXPECT_GT(r->probabilities[i], r->probabilities[2] + 0.25) << "pose " << i;
        continue;
      }
      EXPECT_EQ(r->collision[i], expect[i]) << "pose " << i << " p " << r->probabilities[i];
    }

    client::RobotQuery rq;
    rq.joints = q_in;
    rq.joints.insert(rq.joints.end(), q_out.begin(), q_out.end());
    rq.X_WB = X_WB;
    auto robot = client.QueryRobot(scene->id, rq);
    ASSERT_TRUE(robot.ok()) << robot.status();
    ASSERT_EQ(robot->collision.size(), 2u);
    EXPECT_EQ(robot->out_of_volume[0], 0);
    EXPECT_EQ(robot->collision[0], 1) << "p " << robot->probabilities[0];
    EXPECT_EQ(robot->collision[1], 0) << "p " << robot->probabilities[1];
  }
  (*server)->Shutdown(0ms, 0ms);
}

// Issue 17 finding 1, as a client sent it: a default server (point-distance)
// with an object whose points lie 1e30 m from their centroid. Before the
// fix, Grid::Cell converted the far coordinates to int and the server died.
// The service edge now refuses coordinates beyond 1e6 m naming the field
// (finding 6); the checker itself handles them too
// (PointDistanceChecker.FarObjectPointsAreHandled). The server carries on.
TEST(ServedCheckers, FarObjectPointsDoNotCrashPointDistance) {
  ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "";
  c.log_requests = false;
  c.drain_grace_ms = 0;
  c.robot = false;
  auto server = CollisionServer::Start(c, checkers::BuiltinCheckers());
  ASSERT_TRUE(server.ok()) << server.status();
  client::CollisionClient client((*server)->InProcessChannel(), client::ClientOptions{});
  const float scene_points[3] = {0, 0, 0};
  const float far_points[6] = {1e30f, 0, 0, -1e30f, 0, 0};
  auto scene = client.UploadScene(scene_points, 1);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto far = client.UploadObject(far_points, 2);
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.status().code(), absl::StatusCode::kInvalidArgument) << far.status();
  EXPECT_NE(far.status().message().find("coordinate"), std::string::npos) << far.status();
  // Still serving: the largest accepted spread (about 1e6 m) queries fine.
  const float wide_points[6] = {9e5f, 0, 0, -9e5f, 0, 0};
  auto object = client.UploadObject(wide_points, 2);
  ASSERT_TRUE(object.ok()) << object.status();
  const float pose[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.1f};
  auto r = client.QueryPoses(scene->id, object->id, pose, 1);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->out_of_volume[0], 0);
  EXPECT_EQ(r->collision[0], 0);  // both points are 9e5 m from the scene point
  (*server)->Shutdown(0ms, 0ms);
}

}  // namespace
}  // namespace scn::service
