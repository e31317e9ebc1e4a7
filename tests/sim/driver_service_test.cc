// The real scn_sim_driver process on a loopback port, driven through the
// gRPC API by the C++ client: reset a seeded scene, read the camera and a
// depth image, execute, grasp and release, read the metrics; bad requests
// get INVALID_ARGUMENT and change nothing.
#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "client/robot_driver_client.h"
#include "client/sim_control_client.h"
#include "core/common/child_process.h"
#include "core/geometry/pose.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"
#include "tests/common/test_files.h"

namespace scn::client {
namespace {

using namespace std::chrono_literals;

// The driver as a child process, listening on a port the OS picks.
class DriverProcess {
 public:
  explicit DriverProcess(std::vector<std::string> extra = {"--real-time-factor", "0"}) {
    dir_ = testing::MakeTempDir("scn_sim_driver_test");
    const std::string port_file = dir_ + "/port";
    std::vector<std::string> args = {
        SCN_SIM_DRIVER_BIN, "--listen", "127.0.0.1:0", "--port-file", port_file,
        "--num-objects",    "3"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto started = ChildProcess::Start(std::move(args), dir_ + "/driver.log", port_file, 60s);
    if (started.ok()) process_ = std::move(*started);
  }
  std::string target() const { return ok() ? process_->target() : ""; }
  bool ok() const { return process_ != nullptr; }
  std::string log() const {
    std::ifstream in(dir_ + "/driver.log");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string dir_;
  std::unique_ptr<ChildProcess> process_;  // SIGTERM when the suite ends
};

class DriverServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { driver_ = new DriverProcess(); }
  static void TearDownTestSuite() { delete driver_; }
  void SetUp() override {
    ASSERT_TRUE(driver_->ok()) << driver_->log();
    RobotDriverClientOptions options;
    options.target = driver_->target();
    auto c = RobotDriverClient::Connect(options);
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::move(*c);
    SimControlClientOptions sim_options;
    sim_options.target = driver_->target();
    auto s = SimControlClient::Connect(sim_options);
    ASSERT_TRUE(s.ok()) << s.status();
    sim_ = std::move(*s);
  }
  static DriverProcess* driver_;
  std::unique_ptr<RobotDriverClient> client_;
  std::unique_ptr<SimControlClient> sim_;
};
DriverProcess* DriverServiceTest::driver_ = nullptr;

// A top-down grasp of the box's narrower horizontal side: the TCP pose in W
// and the box's width across the fingers.
struct BoxGrasp {
  Pose X_WT;
  double width;
};
BoxGrasp TopDownGrasp(const SimObjectTruth& box) {
  const Mat3 R = box.X_WO.linear();
  const Vec3 ext = box.bounds_O.extent();
  int up = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(R.col(i).z()) > std::abs(R.col(up).z())) up = i;
  const int a = (up + 1) % 3, b = (up + 2) % 3;
  const int across = ext[a] < ext[b] ? a : b;
  Vec3 y = R.col(across);
  y.z() = 0;
  y.normalize();
  const Vec3 z(0, 0, -1);
  Pose X = Pose::Identity();
  X.linear().col(0) = y.cross(z);
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  const double top = box.X_WO.translation().z() + 0.5 * ext[up];
  X.translation() = box.X_WO.translation();
  X.translation().z() = std::max(top - 0.02, 0.015);
  return {X, ext[across]};
}

TEST_F(DriverServiceTest, HealthAndRobotInfo) {
  EXPECT_TRUE(client_->CheckHealth().ok());
  auto info = client_->GetRobotInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->arm_model, "franka_panda");
  EXPECT_EQ(info->dof, 7);
  EXPECT_EQ(info->link_names.size(), 11u);
  EXPECT_TRUE(info->simulated);
  EXPECT_NEAR(info->X_FT.translation().z(), panda::kTcpOffset, 1e-12);
  EXPECT_GT(info->control_rate_hz, 0);
}

TEST_F(DriverServiceTest, CameraAndDepthWithTheRobotInView) {
  ASSERT_TRUE(sim_->SimReset({"procedural", 5, 4, {}}).ok());
  auto cam = client_->GetCameraInfo("");
  ASSERT_TRUE(cam.ok()) << cam.status();
  EXPECT_EQ(cam->intrinsics.width, 640);
  EXPECT_EQ(cam->depth_encoding, "32FC1");
  auto info = client_->GetRobotInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_TRUE((info->X_WB * cam->X_BC).isApprox(cam->X_WC, 1e-9));
  DepthCaptureRequest segmented;
  segmented.sim_segments = true;
  auto frame = client_->CaptureDepth(segmented);
  ASSERT_TRUE(frame.ok()) << frame.status();
  ASSERT_EQ(frame->image.depth.size(), 640u * 480u);
  int robot = 0, valid = 0;
  for (size_t i = 0; i < frame->image.depth.size(); ++i) {
    valid += frame->image.depth[i] > 0;
    const int s = frame->image.segment[i];
    robot += s >= 0 && frame->sim_label_kinds[s] == "robot";
  }
  EXPECT_GT(valid, 100000);
  EXPECT_GT(robot, 2000);
  EXPECT_EQ(frame->state.status, RobotMotionStatus::kIdle);
  EXPECT_TRUE(frame->X_BC.isApprox(cam->X_BC, 1e-9));
  // The wrist camera rides on the hand: its pose at capture is the hand's
  // (forward kinematics of the stamped joint state) times X_HC.
  auto wrist_info = client_->GetCameraInfo("wrist");
  ASSERT_TRUE(wrist_info.ok()) << wrist_info.status();
  EXPECT_EQ(wrist_info->attached_to, "hand");
  DepthCaptureRequest wrist_request = segmented;
  wrist_request.camera = "wrist";
  auto wrist = client_->CaptureDepth(wrist_request);
  ASSERT_TRUE(wrist.ok()) << wrist.status();
  EXPECT_EQ(wrist->image.width, wrist_info->intrinsics.width);
  const Pose X_BH = panda::ForwardKinematics(wrist->state.q)[static_cast<int>(panda::Frame::kHand)];
  EXPECT_TRUE((X_BH * wrist_info->X_HC).isApprox(wrist->X_BC, 1e-9));
  int table = 0;
  for (size_t i = 0; i < wrist->image.segment.size(); ++i) {
    const int s = wrist->image.segment[i];
    table += s >= 0 && wrist->sim_label_kinds[s] == "table";
  }
  EXPECT_GT(table, 1000);  // looking down at the table
  DepthCaptureRequest ceiling;
  ceiling.camera = "ceiling";
  EXPECT_EQ(client_->CaptureDepth(ceiling).status().code(), absl::StatusCode::kInvalidArgument);
  // Without segments a real driver's frame: depth only.
  auto plain = client_->CaptureDepth(DepthCaptureRequest());
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE(plain->image.segment.empty());
  EXPECT_EQ(plain->image.depth, frame->image.depth);
}

TEST_F(DriverServiceTest, ExecuteGraspReleaseAndMetrics) {
  // A seeded one-box scene whose box fits the open fingers.
  std::optional<SimObjectTruth> box;
  for (uint64_t seed = 1; seed < 40 && !box; ++seed) {
    auto n = sim_->SimReset({"procedural", seed, 1, {"box"}});
    ASSERT_TRUE(n.ok()) << n.status();
    auto truth = sim_->SimGetGroundTruth();
    ASSERT_TRUE(truth.ok());
    ASSERT_EQ(truth->objects.size(), 1u);
    const SimObjectTruth& only = truth->objects[0];
    const BoxGrasp g = TopDownGrasp(only);
    if (g.width < 0.065 && g.width > 0.015 && only.bounds_O.extent().minCoeff() > 0.02) box = only;
  }
  ASSERT_TRUE(box.has_value()) << "no seed gave a graspable box";
  auto info = client_->GetRobotInfo();
  ASSERT_TRUE(info.ok());
  auto start = client_->GetJointState();
  ASSERT_TRUE(start.ok());
  const BoxGrasp g = TopDownGrasp(*box);
  Pose X_pre = g.X_WT;
  X_pre.translation().z() += 0.12;
  auto pre = panda::SolveIk(info->X_WB.inverse() * X_pre, start->q);
  ASSERT_TRUE(pre.ok()) << pre.status();
  auto at = panda::SolveIk(info->X_WB.inverse() * g.X_WT, pre->q);
  ASSERT_TRUE(at.ok()) << at.status();

  int progress = 0;
  auto reach = client_->ExecuteTrajectory({{pre->q, 0.02, false}, {at->q, 0.0, true}}, 1.0,
                                          [&](const RobotJointState&) { ++progress; });
  ASSERT_TRUE(reach.ok()) << reach.status();
  EXPECT_EQ(reach->status, RobotMotionStatus::kReached);
  EXPECT_LT((reach->final_state.q - at->q).norm(), 1e-9);
  EXPECT_GT(progress, 1);
  EXPECT_TRUE(reach->contacts.empty()) << reach->contacts[0].link;

  GripperGraspRequest grasp_request;
  grasp_request.width = g.width;
  grasp_request.speed = 0.1;
  grasp_request.force = 40;
  grasp_request.epsilon_inner = 0.01;
  grasp_request.epsilon_outer = 0.01;
  auto grasp = client_->GripperGrasp(grasp_request);
  ASSERT_TRUE(grasp.ok()) << grasp.status();
  EXPECT_TRUE(grasp->grasped) << grasp->sim_reason;
  EXPECT_NEAR(grasp->width, g.width, 0.002);
  auto lift = client_->ExecuteTrajectory({{pre->q, 0.0, true}}, 1.0, nullptr);
  ASSERT_TRUE(lift.ok());
  EXPECT_EQ(lift->status, RobotMotionStatus::kReached);
  EXPECT_TRUE(lift->final_state.gripper_is_grasped);
  auto truth = sim_->SimGetGroundTruth();
  ASSERT_TRUE(truth.ok());
  ASSERT_EQ(truth->objects.size(), 1u);
  EXPECT_TRUE(truth->objects[0].held);
  EXPECT_GT(truth->objects[0].X_WO.translation().z(), box->X_WO.translation().z() + 0.1);

  auto release = client_->GripperMove(0.08, 0.1);
  ASSERT_TRUE(release.ok());
  EXPECT_TRUE(release->released);
  EXPECT_FALSE(release->grasped);

  auto m = sim_->SimGetMetrics();
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->grasps_attempted, 1);
  EXPECT_EQ(m->grasps_succeeded, 1);
  EXPECT_EQ(m->placements_attempted, 1);
  EXPECT_EQ(m->placements_succeeded, release->placement_succeeded ? 1 : 0);
  EXPECT_GT(m->sim_time_s, 0);
  EXPECT_GT(m->collision_checks, 10);
  auto png = sim_->SimRenderPicture(320, 240);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->substr(1, 3), "PNG");
}

// Ground truth carries the table (top face at z = 0 in W, its thickness)
// and the base pose that RobotInfo reports.
TEST_F(DriverServiceTest, GroundTruthHasTheTableAndTheBase) {
  ASSERT_TRUE(sim_->SimReset({"procedural", 3, 2, {}}).ok());
  auto truth = sim_->SimGetGroundTruth();
  ASSERT_TRUE(truth.ok()) << truth.status();
  EXPECT_EQ(truth->objects.size(), 2u);
  ASSERT_TRUE(truth->table.has_value());
  EXPECT_GT(truth->table->size_x_m, 0.3);
  EXPECT_GT(truth->table->size_y_m, 0.3);
  EXPECT_GT(truth->table->thickness_m, 0.0);
  for (const SimObjectTruth& o : truth->objects) {
    // Resting objects stand on the table top.
    EXPECT_LT(std::abs(o.X_WO.translation().x() - truth->table->center_x_W_m),
              0.5 * truth->table->size_x_m)
        << o.name;
    EXPECT_LT(std::abs(o.X_WO.translation().y() - truth->table->center_y_W_m),
              0.5 * truth->table->size_y_m)
        << o.name;
  }
  auto info = client_->GetRobotInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_TRUE(truth->X_WB.isApprox(info->X_WB, 1e-9));
  auto state = client_->GetJointState();
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_EQ(truth->state.q, state->q);
}

TEST_F(DriverServiceTest, StreamJointState) {
  int n = 0;
  uint64_t last = 0;
  auto s = client_->StreamJointState(200, 2000ms, [&](const RobotJointState& st) {
    last = st.sequence;
    return ++n < 5;
  });
  EXPECT_TRUE(s.ok()) << s;
  EXPECT_EQ(n, 5);
  (void)last;
}

TEST_F(DriverServiceTest, BadRequestsAreInvalidArgumentAndChangeNothing) {
  ASSERT_TRUE(sim_->SimReset({"procedural", 9, 3, {}}).ok());
  auto before = client_->GetJointState();
  auto truth_before = sim_->SimGetGroundTruth();
  ASSERT_TRUE(before.ok() && truth_before.ok());
  auto expect_invalid = [](const absl::Status& s) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_FALSE(s.message().empty());
  };
  RobotWaypoint nan{before->q};
  nan.q[1] = NAN;
  RobotWaypoint beyond{before->q};
  beyond.q[0] = 3.5;
  expect_invalid(client_->ExecuteTrajectory({nan}, 1.0, nullptr).status());
  expect_invalid(client_->ExecuteTrajectory({beyond}, 1.0, nullptr).status());
  expect_invalid(client_->ExecuteTrajectory({}, 1.0, nullptr).status());
  expect_invalid(client_->ExecuteTrajectory({{before->q}}, 2.0, nullptr).status());
  expect_invalid(client_->GripperMove(0.5, 0.1).status());
  GripperGraspRequest pulling;
  pulling.width = 0.04;
  pulling.speed = 0.1;
  pulling.force = -3;
  expect_invalid(client_->GripperGrasp(pulling).status());
  expect_invalid(sim_->SimReset({"moon-base", 1, 3, {}}).status());
  expect_invalid(sim_->SimReset({"procedural", 1, 3, {"spaceship"}}).status());
  expect_invalid(sim_->SimReset({"user", 1, 3, {}}).status());  // started without --objects
  SimPlacementZone inverted;                                    // min > max on both axes
  inverted.min_x_W = 1;
  inverted.min_y_W = 1;
  expect_invalid(sim_->SimSetPlacementZone(inverted));
  auto after = client_->GetJointState();
  auto truth_after = sim_->SimGetGroundTruth();
  ASSERT_TRUE(after.ok() && truth_after.ok());
  EXPECT_EQ(after->q, before->q);
  EXPECT_EQ(after->finger_width, before->finger_width);
  ASSERT_EQ(truth_after->objects.size(), truth_before->objects.size());
  for (size_t i = 0; i < truth_after->objects.size(); ++i)
    EXPECT_EQ(truth_after->objects[i].name, truth_before->objects[i].name);
  auto m = sim_->SimGetMetrics();
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->grasps_attempted, 0);
}

// What the client library cannot send: a waypoint with 6 joint values.
TEST_F(DriverServiceTest, WrongJointCountIsInvalidArgument) {
  auto channel = grpc::CreateChannel(driver_->target(), grpc::InsecureChannelCredentials());
  auto stub = scn::robot::v1::RobotDriver::NewStub(channel);
  auto before = client_->GetJointState();
  ASSERT_TRUE(before.ok());
  scn::robot::v1::ExecuteTrajectoryRequest req;
  auto* w = req.add_waypoints();
  for (int j = 0; j < 6; ++j) w->add_q(before->q[j]);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  auto reader = stub->ExecuteTrajectory(&ctx, req);
  scn::robot::v1::TrajectoryProgress msg;
  EXPECT_FALSE(reader->Read(&msg));
  const grpc::Status st = reader->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("7"), std::string::npos) << st.error_message();
  auto after = client_->GetJointState();
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->q, before->q);
}

TEST_F(DriverServiceTest, ReflectionListsBothServices) {
  const std::string cmd =
      std::string(SCN_PYTHON) + " " + SCN_REFLECTION_CHECK + " --target " + driver_->target() +
      " --service scn.robot.v1.RobotDriver --service scn.robot.v1.SimControl 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[512];
  std::string out;
  while (std::fgets(buf, sizeof(buf), p)) out += buf;
  EXPECT_EQ(::pclose(p), 0) << out;
}

// Stop and cancellation need a motion that takes robot time: a driver paced
// to the wall clock.
TEST(DriverRealTimeTest, StopAndCancelEndTheMotionAtOnce) {
  DriverProcess driver({"--real-time-factor", "1"});
  ASSERT_TRUE(driver.ok()) << driver.log();
  RobotDriverClientOptions options;
  options.target = driver.target();
  auto client = RobotDriverClient::Connect(options);
  ASSERT_TRUE(client.ok()) << client.status();
  auto start = (*client)->GetJointState();
  ASSERT_TRUE(start.ok());
  RobotWaypoint goal{start->q};
  goal.q[0] += 1.5;  // 0.69 s at joint 1's velocity limit

  absl::StatusOr<TrajectoryResult> result;
  std::thread mover([&] { result = (*client)->ExecuteTrajectory({goal}, 1.0, nullptr); });
  std::this_thread::sleep_for(200ms);
  auto stopped = (*client)->Stop();
  mover.join();
  ASSERT_TRUE(stopped.ok()) << stopped.status();
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->status, RobotMotionStatus::kStopped);
  const double moved = result->final_state.q[0] - start->q[0];
  EXPECT_GT(moved, 0.05);
  EXPECT_LT(moved, 1.4);

  // A client that gives up (deadline) stops the arm as well.
  RobotDriverClientOptions impatient = options;
  impatient.motion_deadline = 150ms;
  auto quick = RobotDriverClient::Connect(impatient);
  ASSERT_TRUE(quick.ok());
  auto from = (*quick)->GetJointState();
  ASSERT_TRUE(from.ok());
  RobotWaypoint further{from->q};
  further.q[0] += 1.2;  // 0.55 s of motion, the deadline is 0.15 s
  auto gave_up = (*quick)->ExecuteTrajectory({further}, 1.0, nullptr);
  EXPECT_EQ(gave_up.status().code(), absl::StatusCode::kDeadlineExceeded) << gave_up.status();
  std::this_thread::sleep_for(100ms);
  auto after = (*quick)->GetJointState();
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->status, RobotMotionStatus::kStopped);
  EXPECT_GT(after->q[0], from->q[0] + 0.01);    // it moved
  EXPECT_LT(after->q[0], further.q[0] - 0.01);  // but did not reach the goal
  std::this_thread::sleep_for(300ms);
  auto later = (*quick)->GetJointState();
  ASSERT_TRUE(later.ok());
  EXPECT_EQ(later->q, after->q);  // and it does not move on
}

}  // namespace
}  // namespace scn::client
