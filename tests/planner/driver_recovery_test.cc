// planner/driver_recovery.h over a scripted driver: the tracker remembers
// the last state of every answer and turns a clock that went back into
// Unavailable; recovery waits for the driver within its bound and goes on
// only when the arm is where it was.
#include "planner/driver_recovery.h"

#include <gtest/gtest.h>

#include <deque>

namespace scn::planner {
namespace {

using namespace std::chrono_literals;

// Answers GetRobotInfo with `info_results` in turn (then OK), GetJointState
// with `state`.
class ScriptedDriver : public client::RobotDriver {
 public:
  std::deque<absl::Status> info_results;
  client::RobotJointState state;
  int info_calls = 0;

  absl::StatusOr<client::RobotInfo> GetRobotInfo() override {
    ++info_calls;
    if (!info_results.empty()) {
      absl::Status s = info_results.front();
      info_results.pop_front();
      if (!s.ok()) return s;
    }
    return client::RobotInfo();
  }
  absl::StatusOr<client::RobotJointState> GetJointState() override { return state; }
  absl::Status StreamJointState(double, std::chrono::milliseconds,
                                const std::function<bool(const client::RobotJointState&)>&)
      override {
    return absl::UnimplementedError("");
  }
  absl::StatusOr<client::TrajectoryResult> ExecuteTrajectory(
      const std::vector<client::RobotWaypoint>&, double,
      const std::function<void(const client::RobotJointState&)>& on_progress) override {
    client::RobotJointState s = state;
    s.stamp_s += 0.5;
    if (on_progress) on_progress(s);
    state = s;
    client::TrajectoryResult r;
    r.status = client::RobotMotionStatus::kReached;
    r.final_state = s;
    return r;
  }
  absl::StatusOr<client::RobotJointState> Stop() override { return state; }
  absl::StatusOr<client::GripperOutcome> GripperMove(double, double) override {
    return client::GripperOutcome();
  }
  absl::StatusOr<client::GripperOutcome> GripperGrasp(const client::GripperGraspRequest&) override {
    return client::GripperOutcome();
  }
  absl::StatusOr<client::RobotCameraInfo> GetCameraInfo(const std::string&) override {
    return client::RobotCameraInfo();
  }
  absl::StatusOr<client::DepthFrame> CaptureDepth(const client::DepthCaptureRequest&) override {
    client::DepthFrame f;
    f.state = state;
    return f;
  }
};

client::RobotJointState At(double stamp_s, double q0) {
  client::RobotJointState s;
  s.stamp_s = stamp_s;
  s.q[0] = q0;
  return s;
}

TEST(TrackedDriver, RemembersTheLastStateAndRefusesAClockThatWentBack) {
  ScriptedDriver raw;
  raw.state = At(1.0, 0.1);
  TrackedDriver tracked(&raw);
  EXPECT_FALSE(tracked.last_state().has_value());
  ASSERT_TRUE(tracked.GetJointState().ok());
  ASSERT_TRUE(tracked.ExecuteTrajectory({}, 1.0, nullptr).ok());
  EXPECT_EQ(tracked.last_state()->stamp_s, 1.5);
  raw.state = At(0.0, 0.0);  // a restarted driver's clock
  const absl::StatusOr<client::RobotJointState> after = tracked.GetJointState();
  EXPECT_EQ(after.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(after.status().message().find("clock went back from 1.500 s to 0.000 s"),
            std::string::npos)
      << after.status();
  EXPECT_TRUE(IsDriverLost(after.status()));
  EXPECT_EQ(tracked.CaptureDepth({}).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(tracked.last_state()->stamp_s, 1.5);  // still where the arm last was
  tracked.Rebase(raw.state);
  EXPECT_TRUE(tracked.GetJointState().ok());
}

TEST(RecoverDriver, WaitsForTheDriverAndGoesOnWhenTheArmIsWhereItWas) {
  ScriptedDriver raw;
  raw.info_results = {absl::UnavailableError("down"), absl::UnavailableError("down")};
  raw.state = At(0.0, 0.105);
  DriverRecoveryOptions options;
  options.poll = 1ms;
  double waited_s = -1;
  const auto now = RecoverDriver(&raw, At(2.0, 0.1), options, &waited_s);
  ASSERT_TRUE(now.ok()) << now.status();
  EXPECT_EQ(raw.info_calls, 3);
  EXPECT_GE(waited_s, 0.0);
  EXPECT_EQ(now->q[0], 0.105);
}

TEST(RecoverDriver, EndsWhenTheArmMovedOrTheDriverStaysAway) {
  ScriptedDriver raw;
  raw.state = At(0.0, 0.5);
  DriverRecoveryOptions options;
  options.poll = 1ms;
  double waited_s = 0;
  const auto moved = RecoverDriver(&raw, At(2.0, 0.1), options, &waited_s);
  EXPECT_EQ(moved.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(moved.status().message().find("not where it was: joint 1 at 0.5000 rad, was 0.1000"),
            std::string::npos)
      << moved.status();
  EXPECT_EQ(RecoverDriver(&raw, std::nullopt, options, &waited_s).status().code(),
            absl::StatusCode::kFailedPrecondition);

  options.wait = 20ms;
  for (int i = 0; i < 1000; ++i) raw.info_results.push_back(absl::UnavailableError("down"));
  const auto away = RecoverDriver(&raw, At(2.0, 0.5), options, &waited_s);
  EXPECT_EQ(away.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(away.status().message().find("did not answer again within 20 ms"), std::string::npos)
      << away.status();
  EXPECT_GE(waited_s, 0.02);
}

}  // namespace
}  // namespace scn::planner
