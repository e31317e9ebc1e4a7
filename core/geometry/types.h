// Core geometric types. Frames follow the X_AB convention: X_AB is the pose
// of frame B expressed in frame A; p_AQ is point Q expressed in frame A.
// All lengths are metres.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace scn {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
// A rigid transform. Eigen::Isometry3d is used everywhere (not Affine) so
// inverses are cheap and exact.
using Pose = Eigen::Isometry3d;

// A point cloud: row-major n x 3 float32, metres, in the frame its name
// states (cloud_W, cloud_C, ...). Row i is point i.
using PointCloud = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A triangle mesh in its own (object) frame. Faces are counter-clockwise seen
// from outside, so normals point out. Vertices row-major n x 3 double.
struct TriangleMesh {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> vertices;
  Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces;

  int64_t num_vertices() const { return vertices.rows(); }
  int64_t num_faces() const { return faces.rows(); }
  bool empty() const { return faces.rows() == 0; }
};

// Axis-aligned box, min and max corners.
struct Aabb {
  Vec3 min = Vec3::Constant(0);
  Vec3 max = Vec3::Constant(0);
  Vec3 extent() const { return max - min; }
  Vec3 center() const { return 0.5 * (min + max); }
  bool Contains(const Vec3& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
};

}  // namespace scn
