#include "core/sim/internal/bodies.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/status.h"

namespace scn::sim::internal {
namespace {

fcl::Transform3d ToFcl(const Pose& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

bool Overlap(const Aabb& a, const Aabb& b) {
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

Aabb TableBox(const TableSpec& t) {
  Aabb box;
  box.min = Vec3(t.center_x - 0.5 * t.size_x, t.center_y - 0.5 * t.size_y, -t.thickness);
  box.max = Vec3(t.center_x + 0.5 * t.size_x, t.center_y + 0.5 * t.size_y, 0.0);
  return box;
}

// True when some shell of `inner` lies inside `outer` (no crossing triangles).
bool ShellInside(const Body& inner, const Pose& X_Wi, const Body& outer, const Pose& X_Wo) {
  const Pose X_OI = X_Wo.inverse() * X_Wi;
  for (int v : inner.shell_representatives) {
    const Vec3 p_O = X_OI * inner.mesh->mesh().vertices.row(v).transpose();
    if (outer.mesh->bounds().Contains(p_O) && outer.mesh->WindingNumber(p_O) > 0.5) return true;
  }
  return false;
}

}  // namespace

std::shared_ptr<const Body> MakeBody(const TriangleMesh& mesh) {
  auto body = std::make_shared<Body>();
  body->mesh = CollisionMesh::Create(mesh);
  body->bvh = scn::internal::BuildObbrssBvh(mesh);
  body->shell_representatives = scn::internal::MeshShellRepresentatives(mesh);
  for (int64_t i = 0; i < mesh.num_vertices(); ++i)
    body->radius = std::max(body->radius, mesh.vertices.row(i).norm());
  return body;
}

double Penetration(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb) {
  if (a.mesh->mesh().empty() || b.mesh->mesh().empty()) return 0;
  if (!Overlap(TransformBounds(X_Wa, a.mesh->bounds()), TransformBounds(X_Wb, b.mesh->bounds())))
    return 0;
  fcl::CollisionRequestd request(64, /*enable_contact=*/true);
  fcl::CollisionResultd result;
  fcl::collide(a.bvh.get(), ToFcl(X_Wa), b.bvh.get(), ToFcl(X_Wb), request, result);
  if (result.isCollision()) {
    double depth = 0;
    for (size_t i = 0; i < result.numContacts(); ++i)
      depth = std::max(depth, result.getContact(i).penetration_depth);
    // Touching triangles may report zero depth; a contact is still a contact.
    return std::max(depth, 1e-6);
  }
  if (ShellInside(a, X_Wa, b, X_Wb) || ShellInside(b, X_Wb, a, X_Wa)) {
    fcl::DistanceRequestd dreq;
    fcl::DistanceResultd dres;
    fcl::distance(a.bvh.get(), ToFcl(X_Wa), b.bvh.get(), ToFcl(X_Wb), dreq, dres);
    return std::max(dres.min_distance, 1e-6);
  }
  return 0;
}

bool Touches(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb) {
  return Penetration(a, X_Wa, b, X_Wb) > 0;
}

double TablePenetration(const Body& a, const Pose& X_Wa, const TableSpec& table) {
  if (!table.present || a.mesh->mesh().empty()) return 0;
  const Aabb box = TableBox(table);
  if (!Overlap(TransformBounds(X_Wa, a.mesh->bounds()), box)) return 0;
  const auto& V = a.mesh->mesh().vertices;
  double depth = 0;
  Aabb vertex_bounds;
  vertex_bounds.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  vertex_bounds.max = -vertex_bounds.min;
  for (int64_t i = 0; i < V.rows(); ++i) {
    const Vec3 p = X_Wa * Vec3(V.row(i).transpose());
    vertex_bounds.min = vertex_bounds.min.cwiseMin(p);
    vertex_bounds.max = vertex_bounds.max.cwiseMax(p);
    if (!box.Contains(p)) continue;
    const Vec3 to_min = p - box.min, to_max = box.max - p;
    depth = std::max(depth, std::min(to_min.minCoeff(), to_max.minCoeff()));
  }
  if (depth > 0) return depth;
  // Triangles lie inside their vertices' bounds: apart from the box, no touch.
  if (!Overlap(vertex_bounds, box)) return 0;
  // No vertex inside: triangles may still cross the box's edges.
  fcl::Boxd shape(table.size_x, table.size_y, table.thickness);
  Pose X_WT = Pose::Identity();
  X_WT.translation() = Vec3(table.center_x, table.center_y, -0.5 * table.thickness);
  fcl::CollisionRequestd request(8, true);
  fcl::CollisionResultd result;
  fcl::collide(&shape, ToFcl(X_WT), a.bvh.get(), ToFcl(X_Wa), request, result);
  if (!result.isCollision()) return 0;
  for (size_t i = 0; i < result.numContacts(); ++i)
    depth = std::max(depth, result.getContact(i).penetration_depth);
  return std::max(depth, 1e-6);
}

bool TouchesTable(const Body& a, const Pose& X_Wa, const TableSpec& table) {
  return TablePenetration(a, X_Wa, table) > 0;
}

Nearest NearestPoints(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb) {
  fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
  fcl::DistanceResultd result;
  fcl::distance(a.bvh.get(), ToFcl(X_Wa), b.bvh.get(), ToFcl(X_Wb), request, result);
  Nearest out;
  out.distance = result.min_distance;
  out.p_a_W = result.nearest_points[0];
  out.p_b_W = result.nearest_points[1];
  out.triangle_b = result.b2;
  return out;
}

std::vector<int> CrossingTrianglesOfB(const Body& a, const Pose& X_Wa, const Body& b,
                                      const Pose& X_Wb, int max_pairs) {
  std::vector<int> out;
  if (a.mesh->mesh().empty() || b.mesh->mesh().empty()) return out;
  fcl::CollisionRequestd request(max_pairs, /*enable_contact=*/false);
  fcl::CollisionResultd result;
  fcl::collide(a.bvh.get(), ToFcl(X_Wa), b.bvh.get(), ToFcl(X_Wb), request, result);
  for (size_t i = 0; i < result.numContacts(); ++i) out.push_back(result.getContact(i).b2);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

Vec3 FaceNormal_W(const Body& body, const Pose& X_Wb, int f) {
  const TriangleMesh& m = body.mesh->mesh();
  if (f < 0 || f >= m.num_faces()) return Vec3::Zero();
  const Vec3 a = m.vertices.row(m.faces(f, 0)).transpose();
  const Vec3 b = m.vertices.row(m.faces(f, 1)).transpose();
  const Vec3 c = m.vertices.row(m.faces(f, 2)).transpose();
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  return len > 0 ? Vec3(X_Wb.linear() * (n / len)) : Vec3::Zero();
}

Bodies::Bodies(const panda::LinkCollisionModel& model) {
  for (int l = 0; l < panda::kNumLinks; ++l)
    links_.push_back(MakeBody(model.shape(static_cast<panda::Link>(l)).mesh_L));
}

}  // namespace scn::sim::internal
