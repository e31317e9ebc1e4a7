#include "core/robot/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/common/random.h"

namespace scn::panda {
namespace {

using Mat4 = Eigen::Matrix4d;

// 4x4 building blocks written out entry by entry (no Eigen geometry module).
Mat4 Trans(double x, double y, double z) {
  Mat4 T = Mat4::Identity();
  T(0, 3) = x;
  T(1, 3) = y;
  T(2, 3) = z;
  return T;
}
Mat4 RotX(double a) {
  Mat4 T = Mat4::Identity();
  T(1, 1) = std::cos(a);
  T(1, 2) = -std::sin(a);
  T(2, 1) = std::sin(a);
  T(2, 2) = std::cos(a);
  return T;
}
Mat4 RotY(double a) {
  Mat4 T = Mat4::Identity();
  T(0, 0) = std::cos(a);
  T(0, 2) = std::sin(a);
  T(2, 0) = -std::sin(a);
  T(2, 2) = std::cos(a);
  return T;
}
Mat4 RotZ(double a) {
  Mat4 T = Mat4::Identity();
  T(0, 0) = std::cos(a);
  T(0, 1) = -std::sin(a);
  T(1, 0) = std::sin(a);
  T(1, 1) = std::cos(a);
  return T;
}

// Reads `jointN: ... key: value` pairs from the shared kinematics.yaml.
std::map<std::string, std::map<std::string, double>> ReadYaml(const std::string& path) {
  std::map<std::string, std::map<std::string, double>> out;
  std::ifstream in(path);
  std::string line, joint;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key =
        line.substr(line.find_first_not_of(' '), colon - line.find_first_not_of(' '));
    const std::string value = line.substr(colon + 1);
    if (line[0] != ' ') {
      joint = key;
    } else if (value.find_first_not_of(' ') != std::string::npos) {
      out[joint][key] = std::stod(value);
    }
  }
  return out;
}

// Chain of 4x4 matrices from the yaml numbers: link1..link8, then hand, TCP.
std::vector<Mat4> YamlChain(const std::map<std::string, std::map<std::string, double>>& yaml,
                            const double* q) {
  std::vector<Mat4> frames;
  Mat4 T = Mat4::Identity();
  for (int j = 1; j <= 8; ++j) {
    const auto& o = yaml.at("joint" + std::to_string(j));
    T = T * Trans(o.at("x"), o.at("y"), o.at("z")) * RotZ(o.at("yaw")) * RotY(o.at("pitch")) *
        RotX(o.at("roll"));
    if (j <= 7) T = T * RotZ(q[j - 1]);
    frames.push_back(T);
  }
  const Mat4 hand = T * RotZ(-M_PI / 4);
  frames.push_back(hand);
  frames.push_back(hand * Trans(0, 0, 0.1034));
  return frames;
}

// Craig (modified) DH parameters as published by Franka, a second route.
Mat4 DhChainFlange(const double* q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double alpha[8] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2, 0};
  Mat4 T = Mat4::Identity();
  for (int i = 0; i < 8; ++i) {
    const double theta = i < 7 ? q[i] : 0.0;
    T = T * RotX(alpha[i]) * Trans(a[i], 0, 0) * RotZ(theta) * Trans(0, 0, d[i]);
  }
  return T;
}

void ExpectPoseNear(const Pose& X, const Mat4& expected, double tol, const std::string& what) {
  EXPECT_LT((X.matrix() - expected).cwiseAbs().maxCoeff(), tol) << what << "\n"
                                                                << X.matrix() << "\nvs\n"
                                                                << expected;
}

const std::string kYamlPath = std::string(SCN_SHARED_DIR) + "/assets/franka_panda/kinematics.yaml";

TEST(KinematicsTest, ZeroConfigurationByHand) {
  const auto X = ForwardKinematics(JointVector::Zero(), 0.0);
  // Worked out by hand from the joint origins: joints 2/3 stack 0.316 up,
  // joints 4/5 move +0.0825 then back and 0.384 up, joint 7 0.088 forward,
  // and link7's z points down, so the flange is 0.107 below link7.
  const Vec3 p4(0.0825, 0, 0.649), p5(0, 0, 1.033), p7(0.088, 0, 1.033);
  EXPECT_LT((X[int(Frame::kLink4)].translation() - p4).norm(), 1e-12);
  EXPECT_LT((X[int(Frame::kLink5)].translation() - p5).norm(), 1e-12);
  EXPECT_LT((X[int(Frame::kLink7)].translation() - p7).norm(), 1e-12);
  EXPECT_LT((X[int(Frame::kLink8)].translation() - Vec3(0.088, 0, 0.926)).norm(), 1e-12);
  EXPECT_LT((X[int(Frame::kTcp)].translation() - Vec3(0.088, 0, 0.8226)).norm(), 1e-12);
  // Flange: x forward, y and z flipped (Rx(pi)); hand yawed by -pi/4 about it.
  const Mat3 R8 = Vec3(1, -1, -1).asDiagonal();
  EXPECT_LT((X[int(Frame::kLink8)].linear() - R8).cwiseAbs().maxCoeff(), 1e-12);
  const double h = std::sqrt(0.5);
  Mat3 R_hand;
  R_hand << h, h, 0, h, -h, 0, 0, 0, -1;
  EXPECT_LT((X[int(Frame::kHand)].linear() - R_hand).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(KinematicsTest, MatchesYamlChainAndDh) {
  const auto yaml = ReadYaml(kYamlPath);
  if (yaml.size() < 8) GTEST_SKIP() << "shared kinematics.yaml not found at " << kYamlPath;
  std::vector<JointVector> configs = {
      JointVector::Zero(), JointVector(Eigen::Map<const JointVector>(kInitialConfiguration))};
  Rng rng(7);
  for (int k = 0; k < 50; ++k) {
    JointVector q;
    for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(kLowerLimits[i], kUpperLimits[i]);
    configs.push_back(q);
  }
  for (const JointVector& q : configs) {
    const auto X = ForwardKinematics(q, 0.0);
    const std::vector<Mat4> ref = YamlChain(yaml, q.data());
    for (int f = 0; f < 8; ++f) ExpectPoseNear(X[f], ref[f], 1e-12, FrameName(Frame(f)));
    ExpectPoseNear(X[int(Frame::kHand)], ref[8], 1e-12, "hand");
    ExpectPoseNear(X[int(Frame::kTcp)], ref[9], 1e-12, "tcp");
    ExpectPoseNear(X[int(Frame::kLink8)], DhChainFlange(q.data()), 1e-12, "flange (DH)");
  }
}

TEST(KinematicsTest, InitialConfigurationValues) {
  const JointVector q = Eigen::Map<const JointVector>(kInitialConfiguration);
  const auto X = ForwardKinematics(q, 0.0);
  // Flange and TCP poses worked out separately (plain 4x4 products of the
  // published DH parameters, evaluated outside this code base).
  Mat4 flange, tcp;
  flange << 0.456809993, -0.456754444, 0.763347894, -0.076330154,  //
      -0.707134280, -0.707079277, 0.000084370, -0.000026912,       //
      0.539708941, -0.539828004, -0.645987605, 0.714577187,        //
      0, 0, 0, 1;
  tcp << 0.645987609, 0.000039279, 0.763347894, 0.002600018,  //
      -0.000038893, -0.999999996, 0.000084370, -0.000018188,  //
      0.763347894, -0.000084191, -0.645987605, 0.647782069,   //
      0, 0, 0, 1;
  ExpectPoseNear(X[int(Frame::kLink8)], flange, 1e-8, "flange");
  ExpectPoseNear(X[int(Frame::kTcp)], tcp, 1e-8, "tcp");
  ExpectPoseNear(X[int(Frame::kLink8)], DhChainFlange(q.data()), 1e-12, "flange (DH)");
}

TEST(KinematicsTest, FingersFollowOpening) {
  const JointVector q = Eigen::Map<const JointVector>(kInitialConfiguration);
  for (double opening : {0.0, 0.03, 0.08, 0.2, -1.0}) {
    const auto X = ForwardKinematics(q, opening);
    const double clamped = std::clamp(opening, 0.0, kMaxOpening);
    const Pose X_HL = X[int(Frame::kHand)].inverse() * X[int(Frame::kLeftFinger)];
    const Pose X_HR = X[int(Frame::kHand)].inverse() * X[int(Frame::kRightFinger)];
    EXPECT_LT((X_HL.translation() - Vec3(0, clamped / 2, kFingerOriginZ)).norm(), 1e-12);
    EXPECT_LT((X_HR.translation() - Vec3(0, -clamped / 2, kFingerOriginZ)).norm(), 1e-12);
    EXPECT_LT((X_HL.linear() - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    const Mat3 Rz_pi = Vec3(-1, -1, 1).asDiagonal();
    EXPECT_LT((X_HR.linear() - Rz_pi).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(KinematicsTest, BatchMatchesSingle) {
  Rng rng(3);
  const int n = 5000;  // above the parallel threshold
  std::vector<double> q(n * kNumJoints), openings(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < kNumJoints; ++j)
      q[i * 7 + j] = rng.Uniform(kLowerLimits[j], kUpperLimits[j]);
    openings[i] = rng.Uniform(0, kMaxOpening);
  }
  std::vector<Pose> batch(n * kNumFrames), batch2(n * kNumFrames);
  ForwardKinematicsBatch(q.data(), n, 0.04, batch.data());
  ForwardKinematicsBatch(q.data(), openings.data(), n, batch2.data());
  for (int i = 0; i < n; i += 97) {
    Pose single[kNumFrames], single2[kNumFrames];
    ForwardKinematics(&q[i * 7], 0.04, single);
    ForwardKinematics(&q[i * 7], openings[i], single2);
    for (int f = 0; f < kNumFrames; ++f) {
      EXPECT_EQ(batch[i * kNumFrames + f].matrix(), single[f].matrix());
      EXPECT_EQ(batch2[i * kNumFrames + f].matrix(), single2[f].matrix());
    }
  }
}

TEST(KinematicsTest, TcpPoseMatchesFullFk) {
  Rng rng(11);
  for (int k = 0; k < 100; ++k) {
    JointVector q;
    for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(-3, 3);
    EXPECT_LT((TcpPose(q).matrix() - ForwardKinematics(q)[int(Frame::kTcp)].matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  }
}

// Rotation vector of R (angle in [0, pi]) by the log map, written out.
Vec3 LogSO3(const Mat3& R) {
  const double c = std::clamp((R.trace() - 1) / 2, -1.0, 1.0);
  const double angle = std::acos(c);
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  if (angle < 1e-9) return 0.5 * w;
  return angle / (2 * std::sin(angle)) * w;
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferences) {
  Rng rng(5);
  const double h = 1e-6;
  for (int k = 0; k < 200; ++k) {
    JointVector q;
    for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(kLowerLimits[i], kUpperLimits[i]);
    const Jacobian J = TcpJacobian(q);
    for (int i = 0; i < kNumJoints; ++i) {
      JointVector qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Pose Xp = TcpPose(qp), Xm = TcpPose(qm);
      const Vec3 v = (Xp.translation() - Xm.translation()) / (2 * h);
      const Vec3 w = LogSO3(Xp.linear() * Xm.linear().transpose()) / (2 * h);
      EXPECT_LT((J.block<3, 1>(0, i) - v).norm(), 1e-5) << "joint " << i;
      EXPECT_LT((J.block<3, 1>(3, i) - w).norm(), 1e-5) << "joint " << i;
    }
  }
}

TEST(KinematicsTest, LimitsMatchSharedYaml) {
  const std::string path = std::string(SCN_SHARED_DIR) + "/assets/franka_panda/joint_limits.yaml";
  const auto yaml = ReadYaml(path);
  if (yaml.size() < 7) GTEST_SKIP() << "shared joint_limits.yaml not found";
  for (int i = 0; i < kNumJoints; ++i) {
    const auto& l = yaml.at("joint" + std::to_string(i + 1));
    EXPECT_EQ(l.at("lower"), kLowerLimits[i]);
    EXPECT_EQ(l.at("upper"), kUpperLimits[i]);
    EXPECT_EQ(l.at("velocity"), kVelocityLimits[i]);
  }
  JointVector q = JointVector::Zero();
  EXPECT_FALSE(WithinLimits(q));  // joint 4 must be negative
  q[3] = -1.0;
  EXPECT_TRUE(WithinLimits(q));
  q[0] = std::nan("");
  EXPECT_FALSE(WithinLimits(q));
}

}  // namespace
}  // namespace scn::panda
