#include "core/geometry/pose.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace scn {

Pose MakePose(const Mat3& R, const Vec3& t) {
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

Pose PoseFromXyzRpy(const Vec3& xyz, const Vec3& rpy) {
  const Mat3 R = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) *
                  Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
                     .toRotationMatrix();
  return MakePose(R, xyz);
}

Mat3 AxisAngle(const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

Eigen::Quaterniond RandomQuaternion(Rng& rng) {
  const double u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2),
                            a * std::cos(2 * M_PI * u2), b * std::sin(2 * M_PI * u3));
}

Mat3 RandomRotation(Rng& rng) { return RandomQuaternion(rng).toRotationMatrix(); }

Mat3 Slerp(const Mat3& R0, const Mat3& R1, double t) {
  const Eigen::Quaterniond q0(R0), q1(R1);
  return q0.slerp(t, q1).normalized().toRotationMatrix();
}

Pose LookAt(const Vec3& eye, const Vec3& target, const Vec3& up_W) {
  const Vec3 z = (target - eye).normalized();
  Vec3 x = z.cross(up_W);
  // Looking along `up`: any horizontal axis will do; pick one that is not
  // parallel to the view direction.
  if (x.norm() < 1e-9) x = z.cross(Vec3::UnitX());
  if (x.norm() < 1e-9) x = z.cross(Vec3::UnitY());
  x.normalize();
  const Vec3 y = z.cross(x);  // points "down" in the image
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return MakePose(R, eye);
}

PointCloud TransformCloud(const Pose& X_AB, const PointCloud& cloud_B) {
  const Eigen::Matrix3f R = X_AB.linear().cast<float>();
  const Eigen::RowVector3f t = X_AB.translation().cast<float>().transpose();
  PointCloud out = (cloud_B * R.transpose()).rowwise() + t;
  return out;
}

void TransformMeshInPlace(const Pose& X_AB, TriangleMesh* mesh) {
  const Mat3 R = X_AB.linear();
  const Eigen::RowVector3d t = X_AB.translation().transpose();
  mesh->vertices = (mesh->vertices * R.transpose()).rowwise() + t;
  if (X_AB.linear().determinant() < 0) {
    mesh->faces.col(1).swap(mesh->faces.col(2));
  }
}

TriangleMesh TransformMesh(const Pose& X_AB, const TriangleMesh& mesh) {
  TriangleMesh out = mesh;
  TransformMeshInPlace(X_AB, &out);
  return out;
}

absl::Status ValidateRotation(const Mat3& R, double tol) {
  if (!R.allFinite()) return absl::InvalidArgumentError("rotation has NaN or infinite entries");
  const double err = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (err > tol) {
    return absl::InvalidArgumentError(
        absl::StrFormat("rotation is not orthonormal: max |R^T R - I| = %.3g > %.3g", err, tol));
  }
  if (R.determinant() <= 0) return absl::InvalidArgumentError("rotation has determinant <= 0");
  return absl::OkStatus();
}

void PoseToRowMajor(const Pose& X, double out[16]) {
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[r * 4 + c] = M(r, c);
}

Pose PoseFromRowMajor(const double in[16]) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = in[r * 4 + c];
  Pose X;
  X.matrix() = M;
  return X;
}

}  // namespace scn
