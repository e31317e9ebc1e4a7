// The planner's check of driver data (planner/frame_check.h): a good frame
// and state pass; NaN, infinite, negative, all-zero and wrongly sized depth,
// and joints or fingers outside their limits, are refused with a message
// that names the fault.
#include "planner/frame_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace scn::planner {
namespace {

client::RobotInfo Info() {
  client::RobotInfo info;
  for (int j = 0; j < panda::kNumJoints; ++j) {
    info.lower[j] = panda::kLowerLimits[j];
    info.upper[j] = panda::kUpperLimits[j];
  }
  info.gripper_max_width = panda::kMaxOpening;
  return info;
}

client::RobotJointState Home() {
  client::RobotJointState s;
  s.q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  s.finger_width = 0.08;
  return s;
}

client::RobotCameraInfo Camera() {
  client::RobotCameraInfo c;
  c.intrinsics.width = 8;
  c.intrinsics.height = 6;
  return c;
}

client::DepthFrame Frame() {
  client::DepthFrame f;
  f.image.width = 8;
  f.image.height = 6;
  f.image.depth.assign(48, 1.2f);
  f.state = Home();
  return f;
}

std::string Check(const client::DepthFrame& f) {
  return std::string(ValidateDepthFrame(f, Camera(), Info()).message());
}

TEST(ValidateJointState, AcceptsAStateInsideTheLimits) {
  EXPECT_TRUE(ValidateJointState(Home(), Info()).ok());
  client::RobotJointState at_limit = Home();
  at_limit.q[3] = panda::kUpperLimits[3] + 0.004;  // within the slack
  EXPECT_TRUE(ValidateJointState(at_limit, Info()).ok());
}

TEST(ValidateJointState, RefusesJointsPastTheirLimitsAndNonFiniteValues) {
  client::RobotJointState s = Home();
  s.q[0] = panda::kUpperLimits[0] + 0.2;
  absl::Status st = ValidateJointState(s, Info());
  EXPECT_EQ(st.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("joint 1"), std::string::npos) << st;
  EXPECT_NE(st.message().find("outside its limits"), std::string::npos) << st;

  s = Home();
  s.q[5] = panda::kLowerLimits[5] - 0.01;
  EXPECT_NE(ValidateJointState(s, Info()).message().find("joint 6"), std::string::npos);
  s = Home();
  s.dq[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidateJointState(s, Info()).message().find("not finite"), std::string::npos);
  s = Home();
  s.finger_width = -0.01;
  EXPECT_NE(ValidateJointState(s, Info()).message().find("finger width"), std::string::npos);
  s = Home();
  s.finger_width = 0.2;
  EXPECT_FALSE(ValidateJointState(s, Info()).ok());
}

TEST(ValidateDepthFrame, AcceptsAGoodFrameWithSomePixelsMissing) {
  client::DepthFrame f = Frame();
  f.image.depth[3] = 0;  // no return: allowed
  EXPECT_TRUE(ValidateDepthFrame(f, Camera(), Info()).ok());
}

TEST(ValidateDepthFrame, RefusesNanInfAndNegativeDepth) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity(), -0.5f}) {
    client::DepthFrame f = Frame();
    f.image.depth[8 * 2 + 5] = bad;  // pixel (5, 2)
    f.image.depth[8 * 4 + 1] = bad;
    const absl::Status st = ValidateDepthFrame(f, Camera(), Info());
    EXPECT_EQ(st.code(), absl::StatusCode::kDataLoss) << bad;
    EXPECT_NE(st.message().find("2 pixels with non-finite or negative depth"), std::string::npos)
        << st;
    EXPECT_NE(st.message().find("pixel (5, 2)"), std::string::npos) << st;
  }
}

TEST(ValidateDepthFrame, RefusesAnAllZeroFrame) {
  client::DepthFrame f = Frame();
  f.image.depth.assign(48, 0.0f);
  EXPECT_NE(Check(f).find("0 of 48 pixels have depth"), std::string::npos) << Check(f);
  // Two valid pixels of 48 are under 5 %; three are not.
  f.image.depth[0] = f.image.depth[1] = 1.0f;
  EXPECT_FALSE(ValidateDepthFrame(f, Camera(), Info()).ok());
  f.image.depth[2] = 1.0f;
  EXPECT_TRUE(ValidateDepthFrame(f, Camera(), Info()).ok());
}

TEST(ValidateDepthFrame, RefusesAFrameOfTheWrongSize) {
  client::DepthFrame f = Frame();
  f.image.height = 5;
  f.image.depth.resize(40);
  EXPECT_NE(Check(f).find("8 x 5 pixels, the camera's are 8 x 6"), std::string::npos) << Check(f);
  f = Frame();
  f.image.depth.resize(47);
  EXPECT_NE(Check(f).find("47 depth values for 8 x 6 pixels"), std::string::npos) << Check(f);
}

TEST(ValidateDepthFrame, RefusesAFrameStampedWithABadJointStateOrPose) {
  client::DepthFrame f = Frame();
  f.state.q[1] = 3.0;
  EXPECT_NE(Check(f).find("depth frame's joint state refused: joint 2"), std::string::npos)
      << Check(f);
  f = Frame();
  f.X_BC.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(Check(f).find("X_BC"), std::string::npos) << Check(f);
}

}  // namespace
}  // namespace scn::planner
