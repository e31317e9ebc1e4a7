#include "core/geometry/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace scn {
namespace {

constexpr double kTol = 1e-12;

double MaxAbsDiff(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff(); }

Mat3 Rx(double a) {
  Mat3 R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Mat3 Ry(double a) {
  Mat3 R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Mat3 Rz(double a) {
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}

TEST(PoseTest, MakePoseStoresRotationAndTranslation) {
  const Mat3 R = Rz(0.3);
  const Vec3 t(1, 2, 3);
  const Pose X = MakePose(R, t);
  EXPECT_LT(MaxAbsDiff(X.linear(), R), kTol);
  EXPECT_LT((X.translation() - t).norm(), kTol);
  EXPECT_LT((X * Vec3(1, 0, 0) - (t + R.col(0))).norm(), kTol);
}

TEST(PoseTest, PoseFromXyzRpyMatchesHandComputed) {
  const Vec3 rpy(0.1, -0.4, 1.2);
  const Vec3 xyz(0.5, -1.0, 2.0);
  const Pose X = PoseFromXyzRpy(xyz, rpy);
  EXPECT_LT(MaxAbsDiff(X.linear(), Rz(rpy.z()) * Ry(rpy.y()) * Rx(rpy.x())), kTol);
  EXPECT_LT((X.translation() - xyz).norm(), kTol);

  // A pure yaw of 90 degrees maps x to y.
  const Pose yaw = PoseFromXyzRpy(Vec3::Zero(), Vec3(0, 0, M_PI / 2));
  EXPECT_LT((yaw.linear() * Vec3::UnitX() - Vec3::UnitY()).norm(), kTol);
  // A pure roll of 90 degrees maps y to z.
  const Pose roll = PoseFromXyzRpy(Vec3::Zero(), Vec3(M_PI / 2, 0, 0));
  EXPECT_LT((roll.linear() * Vec3::UnitY() - Vec3::UnitZ()).norm(), kTol);
}

TEST(PoseTest, AxisAngleNormalisesAxis) {
  const Mat3 R = AxisAngle(Vec3(0, 0, 5), M_PI / 2);
  EXPECT_LT(MaxAbsDiff(R, Rz(M_PI / 2)), kTol);
}

TEST(PoseTest, RandomRotationIsOrthonormalAndSeeded) {
  Rng rng(7);
  Rng rng_again(7);
  Vec3 mean_x = Vec3::Zero();
  constexpr int kN = 2000;
  for (int i = 0; i < kN; ++i) {
    const Mat3 R = RandomRotation(rng);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_TRUE(ValidateRotation(R).ok());
    EXPECT_EQ(R, RandomRotation(rng_again));
    mean_x += R.col(0);
  }
  // Uniform rotations send x to a uniform direction: the mean is near zero
  // (standard error about 1 / sqrt(3 kN) per component).
  EXPECT_LT((mean_x / kN).norm(), 0.06);
  EXPECT_NEAR(RandomQuaternion(rng).norm(), 1.0, 1e-12);
}

TEST(PoseTest, SlerpEndpointsAndMidpoint) {
  const Mat3 R0 = Rz(0.2);
  const Mat3 R1 = Rz(1.4);
  EXPECT_LT(MaxAbsDiff(Slerp(R0, R1, 0.0), R0), 1e-12);
  EXPECT_LT(MaxAbsDiff(Slerp(R0, R1, 1.0), R1), 1e-12);
  EXPECT_LT(MaxAbsDiff(Slerp(R0, R1, 0.5), Rz(0.8)), 1e-12);
  Rng rng(3);
  const Mat3 A = RandomRotation(rng), B = RandomRotation(rng);
  EXPECT_LT(MaxAbsDiff(Slerp(A, B, 0.0), A), 1e-9);
  EXPECT_LT(MaxAbsDiff(Slerp(A, B, 1.0), B), 1e-9);
  EXPECT_TRUE(ValidateRotation(Slerp(A, B, 0.37), 1e-9).ok());
}

TEST(PoseTest, ValidateRotationRejectsBadMatrices) {
  EXPECT_TRUE(ValidateRotation(Mat3::Identity()).ok());
  EXPECT_TRUE(ValidateRotation(Rx(0.3) * Ry(-1.0)).ok());

  Mat3 nan = Mat3::Identity();
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ValidateRotation(nan).code(), absl::StatusCode::kInvalidArgument);

  Mat3 inf = Mat3::Identity();
  inf(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ValidateRotation(inf).code(), absl::StatusCode::kInvalidArgument);

  const Mat3 scaled = 1.01 * Mat3::Identity();
  EXPECT_EQ(ValidateRotation(scaled).code(), absl::StatusCode::kInvalidArgument);

  Mat3 sheared = Mat3::Identity();
  sheared(0, 1) = 0.1;
  EXPECT_EQ(ValidateRotation(sheared).code(), absl::StatusCode::kInvalidArgument);

  Mat3 reflection = Mat3::Identity();
  reflection(2, 2) = -1;
  const absl::Status s = ValidateRotation(reflection);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("determinant"), std::string::npos) << s;

  // Within tolerance.
  Mat3 almost = Rz(0.5);
  almost(0, 0) += 1e-5;
  EXPECT_TRUE(ValidateRotation(almost).ok());
  EXPECT_FALSE(ValidateRotation(almost, 1e-7).ok());
}

TEST(PoseTest, LookAtAxes) {
  const Vec3 eye(1, 0, 0.5);
  const Vec3 target(0, 0, 0.5);
  const Pose X_WC = LookAt(eye, target);
  const Mat3 R = X_WC.linear();
  EXPECT_LT((X_WC.translation() - eye).norm(), kTol);
  EXPECT_LT((R.col(2) - Vec3(-1, 0, 0)).norm(), kTol);  // z forward
  EXPECT_LT((R.col(1) - Vec3(0, 0, -1)).norm(), kTol);  // y down
  EXPECT_LT((R.col(0) - Vec3(0, 1, 0)).norm(), kTol);   // x right
  EXPECT_TRUE(ValidateRotation(R, 1e-12).ok());

  // General case: the target is on the optical axis, in front.
  const Vec3 eye2(0.3, -0.7, 1.1), target2(-0.2, 0.4, 0.1);
  const Pose X2 = LookAt(eye2, target2);
  const Vec3 p_C = X2.inverse() * target2;
  EXPECT_NEAR(p_C.x(), 0, 1e-12);
  EXPECT_NEAR(p_C.y(), 0, 1e-12);
  EXPECT_NEAR(p_C.z(), (target2 - eye2).norm(), 1e-12);
  EXPECT_LT(X2.linear().col(1).dot(Vec3::UnitZ()), 0);           // image down is world down-ish
  EXPECT_NEAR(X2.linear().col(0).dot(Vec3::UnitZ()), 0, 1e-12);  // no roll
  EXPECT_TRUE(ValidateRotation(X2.linear(), 1e-12).ok());

  // Looking straight down: up is parallel to the view direction.
  const Pose down = LookAt(Vec3(0, 0, 2), Vec3::Zero());
  EXPECT_TRUE(down.linear().allFinite());
  EXPECT_TRUE(ValidateRotation(down.linear(), 1e-12).ok());
  EXPECT_LT((down.linear().col(2) - Vec3(0, 0, -1)).norm(), kTol);
}

TEST(PoseTest, TransformCloudAndMesh) {
  const Pose X = PoseFromXyzRpy(Vec3(1, 2, 3), Vec3(0.1, 0.2, 0.3));
  PointCloud cloud(2, 3);
  cloud << 0, 0, 0, 1, 0, 0;
  const PointCloud out = TransformCloud(X, cloud);
  ASSERT_EQ(out.rows(), 2);
  EXPECT_LT((out.row(0).cast<double>().transpose() - X.translation()).norm(), 1e-6);
  EXPECT_LT((out.row(1).cast<double>().transpose() - X * Vec3::UnitX()).norm(), 1e-6);

  TriangleMesh mesh;
  mesh.vertices.resize(3, 3);
  mesh.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  mesh.faces.resize(1, 3);
  mesh.faces << 0, 1, 2;
  const TriangleMesh moved = TransformMesh(X, mesh);
  EXPECT_LT((moved.vertices.row(1).transpose() - X * Vec3::UnitX()).norm(), 1e-12);
  EXPECT_EQ(moved.faces(0, 1), 1);

  // A reflection reverses the winding so the faces still point out.
  Pose mirror = Pose::Identity();
  mirror.linear()(2, 2) = -1;
  const TriangleMesh mirrored = TransformMesh(mirror, mesh);
  EXPECT_EQ(mirrored.faces(0, 1), 2);
  EXPECT_EQ(mirrored.faces(0, 2), 1);
}

TEST(PoseTest, RowMajorRoundTrip) {
  const Pose X = PoseFromXyzRpy(Vec3(1, -2, 3), Vec3(0.4, 0.5, -0.6));
  double m[16];
  PoseToRowMajor(X, m);
  EXPECT_DOUBLE_EQ(m[3], 1.0);
  EXPECT_DOUBLE_EQ(m[7], -2.0);
  EXPECT_DOUBLE_EQ(m[11], 3.0);
  EXPECT_DOUBLE_EQ(m[15], 1.0);
  EXPECT_DOUBLE_EQ(m[1], X.linear()(0, 1));
  const Pose Y = PoseFromRowMajor(m);
  EXPECT_LT((X.matrix() - Y.matrix()).cwiseAbs().maxCoeff(), 0.0 + 1e-15);
}

}  // namespace
}  // namespace scn
