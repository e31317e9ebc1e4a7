// Pose and frame helpers on Eigen.
#pragma once

#include <vector>

#include "absl/status/status.h"
#include "core/common/random.h"
#include "core/geometry/types.h"

namespace scn {

// Pose from a rotation and a translation.
Pose MakePose(const Mat3& R, const Vec3& t);
// Pose from translation and roll-pitch-yaw (URDF convention: R = Rz(y) Ry(p) Rx(r)).
Pose PoseFromXyzRpy(const Vec3& xyz, const Vec3& rpy);
// Rotation about `axis` (need not be unit) by `angle` radians.
Mat3 AxisAngle(const Vec3& axis, double angle);
// Uniformly random rotation (Shoemake's method on unit quaternions).
Mat3 RandomRotation(Rng& rng);
Eigen::Quaterniond RandomQuaternion(Rng& rng);
// Spherical linear interpolation between two rotations, t in [0, 1].
Mat3 Slerp(const Mat3& R0, const Mat3& R1, double t);
// Camera pose looking from `eye` towards `target`: OpenCV camera frame
// (x right, y down, z forward). `up_W` is the world's up direction.
Pose LookAt(const Vec3& eye, const Vec3& target, const Vec3& up_W = Vec3::UnitZ());

// Applies X_AB to every row of cloud_B, returning cloud_A.
PointCloud TransformCloud(const Pose& X_AB, const PointCloud& cloud_B);
void TransformMeshInPlace(const Pose& X_AB, TriangleMesh* mesh);
TriangleMesh TransformMesh(const Pose& X_AB, const TriangleMesh& mesh);

// Checks that R is a rotation: finite, |R^T R - I|_max <= tol, det > 0.
absl::Status ValidateRotation(const Mat3& R, double tol = 1e-3);

// Row-major 4x4 (16 doubles) <-> Pose, for files and wire formats.
void PoseToRowMajor(const Pose& X, double out[16]);
Pose PoseFromRowMajor(const double in[16]);

}  // namespace scn
