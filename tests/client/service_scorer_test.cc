// ServiceScorer against an in-process scn_server: the same clouds give the
// same answers as InProcessScorer over the same checker (point-distance,
// exact and deterministic), and a lost scene or object is uploaded again by
// the service under it (a one-target ReplicatedClient), also across a real
// restart of the server; a bare CollisionClient gives the loss back.
#include "client/service_scorer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "client/replicated_client.h"
#include "core/baselines/point_distance_checker.h"
#include "core/checkers/catalogue.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"
#include "core/planning/thresholds.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "server/service.h"
#include "tests/client/scorer_scene.h"

namespace scn::client {
namespace {

using namespace std::chrono_literals;

constexpr int kPointsPerLink = 64;

using scorer_testing::ObjectCloud_O;
using scorer_testing::SceneCloud_B;

class ServiceScorerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    checkers::RegisterBuiltinCheckers(&registry_);
    service::ServerConfig& c = config_;
    c.listen = "127.0.0.1:0";
    c.metrics_listen = "";
    c.checkers = {"point-distance"};
    c.log_requests = false;
    c.drain_grace_ms = 0;
    c.robot_points_per_link = kPointsPerLink;
    c.workers = 2;
    Configure(&c);
    auto s = service::CollisionServer::Start(c, registry_);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = std::move(*s);
    ClientOptions o;
    o.deadline = 20s;
    client_ = std::make_unique<CollisionClient>(server_->InProcessChannel(), o);
    // The planner's service: one target, re-uploads on NOT_FOUND.
    ReplicatedClientOptions ro;
    ro.client = o;
    auto service = ReplicatedClient::Create(ro, {server_->InProcessChannel()});
    ASSERT_TRUE(service.ok()) << service.status();
    service_ = std::move(*service);

    // The same checker in process, with the server's defaults.
    baselines::PointDistanceOptions pd;
    pd.clearance = c.pd_clearance;
    pd.max_object_points = c.pd_max_object_points;
    auto checker = baselines::PointDistanceChecker::Create(pd);
    ASSERT_TRUE(checker.ok()) << checker.status();
    auto robot = RobotCollisionChecker::Create(std::shared_ptr<const CollisionChecker>(
                                                   std::move(*checker)),
                                               panda::LinkCollisionModel::BuiltIn(),
                                               kPointsPerLink);
    ASSERT_TRUE(robot.ok()) << robot.status();
    local_ = std::make_unique<planning::InProcessScorer>(std::move(*robot), X_BM_.inverse());
  }

  // Changes to the server's configuration before it starts.
  virtual void Configure(service::ServerConfig*) {}

  // The server forgets `scene` as set by a scorer with the default options
  // (X_BM identity), as after a restart: released behind the scorer's back.
  void LoseTheScene(const std::vector<float>& scene) {
    const Pose identity = Pose::Identity();
    auto up = client_->UploadScene(scene.data(), scene.size() / 3, &identity, "point-distance");
    ASSERT_TRUE(up.ok()) << up.status();
    ASSERT_TRUE(client_->Release({up->id}).ok());
  }

  // Configurations about the ready pose, some reaching down to the table.
  std::vector<double> Configurations(int n) const { return scorer_testing::ReadyConfigurations(n); }

  // A ServiceScorer on the server, with the test scene set and the test
  // object added on it and on the in-process scorer alike.
  void ConnectBoth(std::unique_ptr<ServiceScorer>* remote, planning::ObjectHandle* remote_object,
                   planning::ObjectHandle* local_object) {
    ServiceScorerOptions o;
    o.X_BM = X_BM_;
    auto r = ServiceScorer::Create(service_.get(), o);
    ASSERT_TRUE(r.ok()) << r.status();
    *remote = std::move(*r);
    const std::vector<float> scene = SceneCloud_B();
    const std::vector<float> object = ObjectCloud_O();
    ASSERT_TRUE((*remote)->SetScene(scene.data(), scene.size() / 3).ok());
    ASSERT_TRUE(local_->SetScene(scene.data(), scene.size() / 3).ok());
    auto ro = (*remote)->AddObject(object.data(), object.size() / 3);
    auto lo = local_->AddObject(object.data(), object.size() / 3);
    ASSERT_TRUE(ro.ok()) << ro.status();
    ASSERT_TRUE(lo.ok()) << lo.status();
    *remote_object = *ro;
    *local_object = *lo;
  }

  // Scores the object at X_BO = translations through both scorers, expects
  // the same answers and returns the remote probabilities.
  std::vector<float> ExpectSamePoseAnswers(ServiceScorer& remote,
                                           const planning::ObjectHandle& remote_object,
                                           const planning::ObjectHandle& local_object,
                                           const std::vector<Vec3>& translations) {
    std::vector<float> poses;
    for (const Vec3& t : translations) {
      float row[12];
      PoseToRow12(Pose(Eigen::Translation3d(t)), row);
      poses.insert(poses.end(), row, row + 12);
    }
    const int64_t n = static_cast<int64_t>(translations.size());
    std::vector<float> pa(n), pb(n);
    std::vector<uint8_t> oa(n), ob(n);
    EXPECT_TRUE(remote.ScoreObjectPoses(remote_object, poses.data(), n, pa.data(), oa.data()).ok());
    EXPECT_TRUE(local_->ScoreObjectPoses(local_object, poses.data(), n, pb.data(), ob.data()).ok());
    EXPECT_EQ(pa, pb);
    EXPECT_EQ(oa, ob);
    return pa;
  }

  const Pose X_BM_ = Pose(Eigen::Translation3d(0.55, 0.0, 0.0));
  checkers::CheckerCatalogue registry_;
  service::ServerConfig config_;
  std::unique_ptr<service::CollisionServer> server_;
  // client_ reaches the server behind the scorer's back (to make it lose
  // clouds); service_ is what the scorers run over.
  std::unique_ptr<CollisionClient> client_;
  std::unique_ptr<ReplicatedClient> service_;
  std::unique_ptr<planning::InProcessScorer> local_;
};

// Rollouts of consecutive configurations about the ready pose (some reach
// the table), as a trajectory query of W waypoints each.
struct TestRollouts {
  std::vector<float> joints;
  std::vector<int32_t> counts;
  planning::TrajectoryScoringQuery Query(int checks_per_segment, float threshold) const {
    planning::TrajectoryScoringQuery q;
    q.joints = joints.data();
    q.waypoint_counts = counts.data();
    q.num_rollouts = static_cast<int64_t>(counts.size());
    q.checks_per_segment = checks_per_segment;
    q.opening = 0.04;
    q.threshold = threshold;
    q.return_step_probabilities = true;
    q.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
    return q;
  }
};
TestRollouts MakeRollouts(const std::vector<double>& q, int rollouts, int waypoints) {
  TestRollouts t;
  for (int r = 0; r < rollouts; ++r) {
    for (int k = 0; k <= waypoints; ++k)
      for (int j = 0; j < 7; ++j)
        t.joints.push_back(static_cast<float>(q[(r * (waypoints + 1) + k) * 7 + j]));
    t.counts.push_back(waypoints);
  }
  return t;
}

void ExpectSameTrajectories(const TrajectoryResult& a, const TrajectoryResult& b) {
  EXPECT_EQ(a.first_collision, b.first_collision);
  EXPECT_EQ(a.cause, b.cause);
  EXPECT_EQ(a.max_probability, b.max_probability);
  EXPECT_EQ(a.step_probabilities, b.step_probabilities);
}

TEST_F(ServiceScorerTest, AnswersAsInProcess) {
  std::unique_ptr<ServiceScorer> remote;
  planning::ObjectHandle remote_object, local_object;
  ASSERT_NO_FATAL_FAILURE(ConnectBoth(&remote, &remote_object, &local_object));
  EXPECT_EQ(remote->checker(), "point-distance");
  EXPECT_DOUBLE_EQ(remote->threshold(), local_->threshold());

  const int n = 200;
  const std::vector<double> q = Configurations(n);
  for (bool held : {false, true}) {
    planning::ConfigurationQuery query;
    query.joints = q.data();
    query.num_configs = n;
    const double opening = 0.04;
    query.openings = &opening;
    query.num_openings = 1;
    query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
    RobotResult a, b;
    if (held) query.held = remote_object;
    ASSERT_TRUE(remote->ScoreConfigurations(query, &a).ok());
    if (held) query.held = local_object;
    ASSERT_TRUE(local_->ScoreConfigurations(query, &b).ok());
    ASSERT_EQ(a.probabilities.size(), static_cast<size_t>(n));
    int colliding = 0;
    for (int i = 0; i < n; ++i) {
      EXPECT_FLOAT_EQ(a.probabilities[i], b.probabilities[i]) << "config " << i << " held " << held;
      EXPECT_EQ(a.out_of_volume[i], b.out_of_volume[i]) << i;
      EXPECT_EQ(a.self_collision[i], b.self_collision[i]) << i;
      EXPECT_EQ(a.within_limits[i], b.within_limits[i]) << i;
      colliding += a.probabilities[i] > local_->threshold();
    }
    // Both answers are informative: some configurations collide, some not.
    EXPECT_GT(colliding, 0);
    EXPECT_LT(colliding, n);
    // Link probabilities on request, the same through the service.
    query.return_links = true;
    if (held) query.held = remote_object;
    ASSERT_TRUE(remote->ScoreConfigurations(query, &a).ok());
    if (held) query.held = local_object;
    ASSERT_TRUE(local_->ScoreConfigurations(query, &b).ok());
    ASSERT_GT(a.num_links, 0);
    EXPECT_EQ(a.num_links, b.num_links);
    ASSERT_EQ(a.link_probabilities.size(), b.link_probabilities.size());
    for (size_t i = 0; i < a.link_probabilities.size(); ++i)
      EXPECT_FLOAT_EQ(a.link_probabilities[i], b.link_probabilities[i]) << "link value " << i;
  }

  // Object poses X_BO: on the cube, beside it, above the table.
  const std::vector<float> pa = ExpectSamePoseAnswers(
      *remote, remote_object, local_object,
      {Vec3(0.5, 0.1, 0.05), Vec3(0.5, -0.2, 0.05), Vec3(0.3, 0.0, 0.2)});
  ASSERT_EQ(pa.size(), 3u);
  EXPECT_GT(pa[0], 0.5f);
  EXPECT_LT(pa[1], 0.5f);

  ASSERT_TRUE(remote->ReleaseObject(remote_object).ok());
  EXPECT_TRUE(absl::IsNotFound(remote->ReleaseObject(remote_object)));
}

// The trajectory query through the service equals the in-process engine
// call and the configuration query on the same scorer (the interface's
// default, which interpolates and asks ScoreConfigurations).
TEST_F(ServiceScorerTest, TrajectoriesAnswerAsInProcessAndAsConfigurations) {
  std::unique_ptr<ServiceScorer> remote;
  planning::ObjectHandle remote_object, local_object;
  ASSERT_NO_FATAL_FAILURE(ConnectBoth(&remote, &remote_object, &local_object));
  const TestRollouts t = MakeRollouts(Configurations(20 * 4), 20, 3);
  const float thr = static_cast<float>(local_->threshold());
  for (bool held : {false, true}) {
    planning::TrajectoryScoringQuery q = t.Query(4, thr);
    TrajectoryResult a, b, c;
    if (held) q.held = remote_object;
    ASSERT_TRUE(remote->ScoreTrajectories(q, &a).ok());
    ASSERT_TRUE(remote->planning::ConfigurationScorer::ScoreTrajectories(q, &c).ok());
    if (held) q.held = local_object;
    ASSERT_TRUE(local_->ScoreTrajectories(q, &b).ok());
    ASSERT_EQ(a.first_collision.size(), 20u);
    ExpectSameTrajectories(a, b);
    ExpectSameTrajectories(a, c);
    int collided = 0;
    for (int32_t f : a.first_collision) collided += f >= 0;
    EXPECT_GT(collided, 0) << "held " << held;  // informative: some collide, some not
    EXPECT_LT(collided, 20) << "held " << held;
    EXPECT_LT(a.checks_scored, c.checks_scored);  // cut at first collisions
  }
  planning::TrajectoryScoringQuery q = t.Query(4, thr);
  q.held = planning::ObjectHandle{"object-never-added"};
  TrajectoryResult r;
  EXPECT_TRUE(absl::IsNotFound(remote->ScoreTrajectories(q, &r)));
  q = t.Query(0, thr);
  EXPECT_TRUE(absl::IsInvalidArgument(remote->ScoreTrajectories(q, &r)));
}

TEST_F(ServiceScorerTest, UploadsAgainWhatTheServiceLost) {
  auto remote = ServiceScorer::Create(service_.get(), {});
  ASSERT_TRUE(remote.ok()) << remote.status();
  const std::vector<float> scene = SceneCloud_B();
  const std::vector<float> object = ObjectCloud_O();
  RobotResult r;
  planning::ConfigurationQuery query;
  const std::vector<double> q = Configurations(4);
  query.joints = q.data();
  query.num_configs = 4;
  EXPECT_TRUE(absl::IsFailedPrecondition((*remote)->ScoreConfigurations(query, &r)));

  ASSERT_TRUE((*remote)->SetScene(scene.data(), scene.size() / 3).ok());
  auto handle = (*remote)->AddObject(object.data(), object.size() / 3);
  ASSERT_TRUE(handle.ok());
  query.held = *handle;
  ASSERT_TRUE((*remote)->ScoreConfigurations(query, &r).ok());
  const std::vector<float> before = r.probabilities;

  // The service forgets both (as after a restart): the scorer uploads the
  // clouds it kept and answers the same.
  const Pose identity = Pose::Identity();
  auto up = client_->UploadScene(scene.data(), scene.size() / 3, &identity, "point-distance");
  ASSERT_TRUE(up.ok());
  ASSERT_TRUE(client_->Release({up->id, handle->id}).ok());
  ASSERT_TRUE((*remote)->ScoreConfigurations(query, &r).ok());
  EXPECT_EQ(r.probabilities, before);
  // The service uploaded the scene and the held object again, once each.
  EXPECT_EQ((*remote)->stats().reuploads, 2);
  EXPECT_EQ(service_->stats().reuploads, 2);

  // An unknown held handle and an unknown checker are clear errors.
  query.held = planning::ObjectHandle{"no-such-object"};
  EXPECT_TRUE(absl::IsNotFound((*remote)->ScoreConfigurations(query, &r)));
  ServiceScorerOptions bad;
  bad.checker = "no-such-checker";
  auto missing = ServiceScorer::Create(service_.get(), bad);
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(absl::IsNotFound(missing.status())) << missing.status();
}

// The scorer keeps no clouds, so what a lost scene costs is the service's
// to say. Over a bare CollisionClient (no re-uploads) the server's NOT_FOUND
// comes back with the call named; over a one-target ReplicatedClient on the
// same channel (what the planner runs on) the scene is uploaded again.
TEST_F(ServiceScorerTest, ALostSceneOverOneChannel) {
  const std::vector<float> scene = SceneCloud_B();
  const std::vector<double> q = Configurations(4);
  planning::ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 4;
  ReplicatedClientOptions one;
  one.client = client_->options();
  auto replicated = ReplicatedClient::Create(one, {client_->channel()});
  ASSERT_TRUE(replicated.ok()) << replicated.status();
  for (bool bare : {true, false}) {
    CollisionService* service =
        bare ? static_cast<CollisionService*>(client_.get()) : replicated->get();
    auto remote = ServiceScorer::Create(service, {});
    ASSERT_TRUE(remote.ok()) << remote.status();
    ASSERT_TRUE((*remote)->SetScene(scene.data(), scene.size() / 3).ok());
    RobotResult before, after;
    ASSERT_TRUE((*remote)->ScoreConfigurations(query, &before).ok());
    ASSERT_NO_FATAL_FAILURE(LoseTheScene(scene));
    const absl::Status st = (*remote)->ScoreConfigurations(query, &after);
    if (bare) {
      EXPECT_TRUE(absl::IsNotFound(st)) << st;
      EXPECT_NE(st.message().find("ScoreConfigurations (QueryRobot)"), absl::string_view::npos)
          << st;
      EXPECT_EQ((*remote)->stats().reuploads, 0);
    } else {
      ASSERT_TRUE(st.ok()) << st;
      EXPECT_EQ(after.probabilities, before.probabilities);
      EXPECT_EQ((*remote)->stats().reuploads, 1);
    }
  }
}

// The server restarts mid-episode (stopped, its cache gone, started again
// on the same port a moment later) under a scorer over one target, as the
// planner runs: the query waits out the restart in CollisionClient's
// UNAVAILABLE retries, the restarted server answers NOT_FOUND, and the
// service uploads the scene and the held object again; same answers.
TEST_F(ServiceScorerTest, RidesOutARestartOfItsServer) {
  const std::string target = "127.0.0.1:" + std::to_string(server_->port());
  ReplicatedClientOptions ro;
  ro.client.target = target;
  ro.client.deadline = 20s;
  ro.client.max_attempts = 40;
  ro.client.initial_backoff = 50ms;
  ro.client.max_backoff = 200ms;
  auto service = ReplicatedClient::Create(ro);
  ASSERT_TRUE(service.ok()) << service.status();
  ServiceScorerOptions so;
  so.X_BM = X_BM_;
  auto remote = ServiceScorer::Create(service->get(), so);
  ASSERT_TRUE(remote.ok()) << remote.status();
  const std::vector<float> scene = SceneCloud_B();
  const std::vector<float> object = ObjectCloud_O();
  ASSERT_TRUE((*remote)->SetScene(scene.data(), scene.size() / 3).ok());
  auto held = (*remote)->AddObject(object.data(), object.size() / 3);
  ASSERT_TRUE(held.ok()) << held.status();
  const std::vector<double> q = Configurations(32);
  planning::ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 32;
  query.held = *held;
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
  RobotResult before, after;
  ASSERT_TRUE((*remote)->ScoreConfigurations(query, &before).ok());

  server_.reset();
  service::ServerConfig again = config_;
  again.listen = target;
  std::unique_ptr<service::CollisionServer> restarted;
  std::thread restarter([&] {
    std::this_thread::sleep_for(300ms);
    auto s = service::CollisionServer::Start(again, registry_);
    if (s.ok()) restarted = std::move(*s);
  });
  const absl::Status st = (*remote)->ScoreConfigurations(query, &after);
  restarter.join();
  ASSERT_NE(restarted, nullptr) << "the server did not start again on " << target;
  ASSERT_TRUE(st.ok()) << st;
  EXPECT_EQ(after.probabilities, before.probabilities);
  EXPECT_EQ(after.self_collision, before.self_collision);
  EXPECT_EQ((*remote)->stats().reuploads, 2);  // the scene and the held object
}

// The scorer reports the checker's threshold; a user's own comes on top
// through the one resolver (planning::ResolveThresholds), as the policy
// applies it.
TEST_F(ServiceScorerTest, ReportsTheCheckersThresholdForTheResolver) {
  auto served = ServiceScorer::Create(service_.get(), {});
  ASSERT_TRUE(served.ok()) << served.status();
  EXPECT_DOUBLE_EQ((*served)->threshold(), local_->threshold());
  EXPECT_EQ((*served)->threshold_source(), "default_threshold");
  planning::ThresholdOverrides o;
  o.all = 0.3;
  ASSERT_NE(o.all, local_->threshold());
  auto own = planning::ResolveThresholds(o, (*served)->threshold(), (*served)->threshold_source());
  ASSERT_TRUE(own.ok()) << own.status();
  EXPECT_DOUBLE_EQ(own->object_pose, 0.3);
  EXPECT_EQ(own->source, "options");
}

// A learned checker whose model carries a planner operating point: the
// scorer reports it for every check, a user's override still wins, and
// each says where it came from.
class PlannerThresholdScorerTest : public ServiceScorerTest {
 protected:
  void Configure(service::ServerConfig* c) override {
    ModelConfig config = *ModelConfigPreset("compact");
    config.default_threshold = 0.54;
    config.planner_threshold = 0.45;
    config.planner_gripper_threshold = 0.6;
    model_path_ = ::testing::TempDir() + "/planner_threshold.scnmodel";
    ASSERT_TRUE(WriteModelFile(model_path_, RandomModelFile(config, 5)).ok());
    c->checkers = {"learned"};
    c->model_path = model_path_;
  }
  std::string model_path_;
};

TEST_F(PlannerThresholdScorerTest, TheModelsPlannerThresholdIsTheDefault) {
  auto served = ServiceScorer::Create(service_.get(), {});
  ASSERT_TRUE(served.ok()) << served.status();
  EXPECT_DOUBLE_EQ((*served)->threshold(), 0.45);
  EXPECT_EQ((*served)->threshold_source(), "planner_threshold");
  auto resolved = planning::ResolveThresholds({}, (*served)->threshold(),
                                              (*served)->threshold_source());
  ASSERT_TRUE(resolved.ok());
  EXPECT_DOUBLE_EQ(resolved->mppi, 0.45);
  EXPECT_EQ(resolved->source, "planner_threshold");
  planning::ThresholdOverrides o;
  o.all = 0.6;
  auto own = planning::ResolveThresholds(o, (*served)->threshold(), (*served)->threshold_source());
  ASSERT_TRUE(own.ok());
  EXPECT_DOUBLE_EQ(own->object_pose, 0.6);
  EXPECT_EQ(own->source, "options");
}

// The model's per-question point reaches the planner through ServerInfo:
// the gripper check takes it, the others the planner threshold.
TEST_F(PlannerThresholdScorerTest, TheModelsPerQuestionPointsReachThePlanner) {
  auto served = ServiceScorer::Create(service_.get(), {});
  ASSERT_TRUE(served.ok()) << served.status();
  const planning::ThresholdOverrides q = (*served)->question_thresholds();
  EXPECT_DOUBLE_EQ(q.gripper_pose, 0.6);
  EXPECT_DOUBLE_EQ(q.configuration, 0);
  EXPECT_DOUBLE_EQ(q.mppi, 0);
  auto resolved = planning::ResolveThresholds({}, (*served)->threshold(),
                                              (*served)->threshold_source(), q);
  ASSERT_TRUE(resolved.ok());
  EXPECT_DOUBLE_EQ(resolved->gripper_pose, 0.6);
  EXPECT_DOUBLE_EQ(resolved->configuration, 0.45);
  EXPECT_DOUBLE_EQ(resolved->mppi, 0.45);
}

// A server with small request limits: the scorer splits larger queries into
// requests the server accepts (without the split they are refused with
// RESOURCE_EXHAUSTED) and the answers are those of one call in process.
class SmallLimitsScorerTest : public ServiceScorerTest {
 protected:
  void Configure(service::ServerConfig* c) override {
    c->max_configs_per_request = 64;
    c->max_poses_per_request = 2;
    c->max_checks_per_request = 50;
  }
};

TEST_F(SmallLimitsScorerTest, SplitsQueriesOverTheServersLimits) {
  std::unique_ptr<ServiceScorer> remote;
  planning::ObjectHandle remote_object, local_object;
  ASSERT_NO_FATAL_FAILURE(ConnectBoth(&remote, &remote_object, &local_object));

  const int n = 200;  // 64 + 64 + 64 + 8
  const std::vector<double> q = Configurations(n);
  std::vector<double> openings(n);
  for (int i = 0; i < n; ++i) openings[i] = 0.08 * i / n;  // one per configuration
  planning::ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = n;
  query.openings = openings.data();
  query.num_openings = n;
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.12));
  query.held = remote_object;
  RobotResult a, b;
  ASSERT_TRUE(remote->ScoreConfigurations(query, &a).ok());
  query.held = local_object;
  ASSERT_TRUE(local_->ScoreConfigurations(query, &b).ok());
  ASSERT_EQ(a.probabilities.size(), static_cast<size_t>(n));
  ASSERT_EQ(a.self_collision.size(), static_cast<size_t>(n));
  ASSERT_EQ(a.within_limits.size(), static_cast<size_t>(n));
  EXPECT_EQ(a.probabilities, b.probabilities);
  EXPECT_EQ(a.out_of_volume, b.out_of_volume);
  EXPECT_EQ(a.self_collision, b.self_collision);
  EXPECT_EQ(a.within_limits, b.within_limits);

  // Five poses in requests of two.
  std::vector<Vec3> translations;
  for (int i = 0; i < 5; ++i) translations.emplace_back(0.3 + 0.05 * i, 0.1, 0.05);
  ExpectSamePoseAnswers(*remote, remote_object, local_object, translations);
  EXPECT_EQ(remote->stats().queries, 2);  // one per call, however it was split

  // 12 rollouts of 3 segments x 4 checks: 48 checks each, so one rollout a
  // request under --max-checks-per-request 50; the answers are one call's.
  const TestRollouts t = MakeRollouts(Configurations(12 * 4), 12, 3);
  planning::TrajectoryScoringQuery tq = t.Query(4, static_cast<float>(local_->threshold()));
  TrajectoryResult ta, tb;
  tq.held = remote_object;
  ASSERT_TRUE(remote->ScoreTrajectories(tq, &ta).ok());
  tq.held = local_object;
  ASSERT_TRUE(local_->ScoreTrajectories(tq, &tb).ok());
  ASSERT_EQ(ta.first_collision.size(), 12u);
  ExpectSameTrajectories(ta, tb);
}

}  // namespace
}  // namespace scn::client
