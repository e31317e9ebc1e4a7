#include "core/perception/robot_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "core/perception/depth_to_cloud.h"
#include "core/robot/kinematics.h"
#include "core/world/label_check.h"

namespace scn::perception {
namespace {

using panda::kNumLinks;
using panda::Link;
using panda::LinkShape;

// A sphere around a link's shape in its frame L; points farther than
// radius + margin from the centre cannot be within the margin of the link.
struct BoundingSphere {
  Vec3 center_L = Vec3::Zero();
  double radius = -1;  // < 0: the link has no geometry
};

// Slack for the triangulation of primitives: a capsule's surface bulges up
// to r (1 - cos(pi / segments)) beyond its triangulated chords (< 1 mm).
constexpr double kSphereSlack = 0.005;

BoundingSphere SphereOf(const TriangleMesh& mesh_L) {
  BoundingSphere s;
  if (mesh_L.num_vertices() == 0) return s;
  const Vec3 lo = mesh_L.vertices.colwise().minCoeff().transpose();
  const Vec3 hi = mesh_L.vertices.colwise().maxCoeff().transpose();
  s.center_L = 0.5 * (lo + hi);
  s.radius = (mesh_L.vertices.rowwise() - s.center_L.transpose()).rowwise().norm().maxCoeff() +
             kSphereSlack;
  return s;
}

// Triangles of a mesh link with their bounding spheres, for culling.
struct MeshTriangles {
  std::vector<Vec3> a, b, c, center;
  std::vector<double> radius;
};

MeshTriangles TrianglesOf(const TriangleMesh& mesh_L) {
  MeshTriangles t;
  for (int64_t f = 0; f < mesh_L.num_faces(); ++f) {
    const Vec3 a = mesh_L.vertices.row(mesh_L.faces(f, 0)).transpose();
    const Vec3 b = mesh_L.vertices.row(mesh_L.faces(f, 1)).transpose();
    const Vec3 c = mesh_L.vertices.row(mesh_L.faces(f, 2)).transpose();
    const Vec3 m = (a + b + c) / 3.0;
    t.a.push_back(a);
    t.b.push_back(b);
    t.c.push_back(c);
    t.center.push_back(m);
    t.radius.push_back(std::max({(a - m).norm(), (b - m).norm(), (c - m).norm()}));
  }
  return t;
}

bool WithinMesh(const MeshTriangles& t, const Vec3& p_L, double margin) {
  for (size_t f = 0; f < t.a.size(); ++f) {
    if ((p_L - t.center[f]).norm() > t.radius[f] + margin) continue;
    if (PointTriangleDistance(p_L, t.a[f], t.b[f], t.c[f]) <= margin) return true;
  }
  return false;
}

}  // namespace

std::array<Pose, kNumLinks> LinkPoses(const panda::JointVector& q, double finger_opening_m) {
  const std::array<Pose, panda::kNumFrames> X_BF = panda::ForwardKinematics(q, finger_opening_m);
  std::array<Pose, kNumLinks> X_BL;
  for (int l = 0; l < kNumLinks; ++l) {
    const int f = panda::LinkFrameIndex(static_cast<Link>(l));
    X_BL[l] = f < 0 ? Pose::Identity() : X_BF[f];
  }
  return X_BL;
}

absl::StatusOr<RobotFilterResult> RemoveRobot(const PointCloud& cloud_B,
                                              const panda::JointVector& q, double finger_opening_m,
                                              const panda::LinkCollisionModel& model,
                                              const RobotFilterOptions& options) {
  if (!q.allFinite() || !std::isfinite(finger_opening_m)) {
    return absl::InvalidArgumentError("RemoveRobot: q and the finger opening must be finite");
  }
  const double margin = options.margin_m;
  if (!std::isfinite(margin) || margin < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("RemoveRobot: margin_m %g must be finite and >= 0", margin));
  }
  if (!cloud_B.allFinite()) return absl::InvalidArgumentError("RemoveRobot: non-finite point");

  const std::array<Pose, kNumLinks> X_BL = LinkPoses(q, finger_opening_m);
  std::array<Pose, kNumLinks> X_LB;
  std::array<BoundingSphere, kNumLinks> sphere;
  std::array<Vec3, kNumLinks> p_BS;  // sphere centres in B
  std::array<MeshTriangles, kNumLinks> triangles;
  for (int l = 0; l < kNumLinks; ++l) {
    const LinkShape& shape = model.shape(static_cast<Link>(l));
    X_LB[l] = X_BL[l].inverse();
    sphere[l] = SphereOf(shape.mesh_L);
    p_BS[l] = X_BL[l] * sphere[l].center_L;
    if (!shape.has_primitives()) triangles[l] = TrianglesOf(shape.mesh_L);
  }

  RobotFilterResult result;
  result.num_input = cloud_B.rows();
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const Vec3 p_B = cloud_B.row(i).transpose().cast<double>();
    int hit = -1;
    for (int l = 0; l < kNumLinks && hit < 0; ++l) {
      if (sphere[l].radius < 0) continue;
      const double reach = sphere[l].radius + margin;
      if ((p_B - p_BS[l]).squaredNorm() > reach * reach) continue;
      const LinkShape& shape = model.shape(static_cast<Link>(l));
      const Vec3 p_L = X_LB[l] * p_B;
      const bool near = shape.has_primitives() ? shape.PrimitiveSignedDistance(p_L) <= margin
                                               : WithinMesh(triangles[l], p_L, margin);
      if (near) hit = l;
    }
    if (hit >= 0) {
      result.removed_index.push_back(int32_t(i));
      ++result.removed_per_link[hit];
    } else {
      result.kept_index.push_back(int32_t(i));
    }
  }
  result.kept_B = SelectRows(cloud_B, result.kept_index);
  return result;
}

}  // namespace scn::perception
