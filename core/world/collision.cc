#include "core/world/collision.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <cmath>
#include <numeric>

#include "core/common/status.h"
#include "core/world/internal/fcl_bvh.h"

namespace scn {
namespace {

using Bvh = internal::ObbrssBvh;

fcl::Transform3d ToFcl(const Pose& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

bool FclCollide(const fcl::CollisionGeometryd* a, const Pose& X_Wa,
                const fcl::CollisionGeometryd* b, const Pose& X_Wb) {
  fcl::CollisionRequestd request;  // one contact, no contact details
  fcl::CollisionResultd result;
  fcl::collide(a, ToFcl(X_Wa), b, ToFcl(X_Wb), request, result);
  return result.isCollision();
}

// Distance between two geometries that do not collide (FCL's value for
// colliding ones is not a penetration depth).
double FclDistance(const fcl::CollisionGeometryd* a, const Pose& X_Wa,
                   const fcl::CollisionGeometryd* b, const Pose& X_Wb) {
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(a, ToFcl(X_Wa), b, ToFcl(X_Wb), request, result);
  return result.min_distance;
}

// The table as FCL sees it: a solid box whose top face is z = 0.
struct TableBox {
  fcl::Boxd box;
  Pose X_WB;
};
TableBox MakeTableBox(double size_x, double size_y, double thickness) {
  Pose X_WB = Pose::Identity();
  X_WB.translation() = Vec3(0, 0, -0.5 * thickness);
  return {fcl::Boxd(size_x, size_y, thickness), X_WB};
}

bool Overlaps(const Aabb& a, const Aabb& b) {
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

// One vertex per connected shell: if no triangles of two meshes cross, each
// shell of one is either wholly inside the other or wholly outside, so one
// vertex per shell decides containment.
std::vector<int> ShellRepresentatives(const TriangleMesh& mesh) {
  std::vector<int> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const int a = find(mesh.faces(f, 0)), b = find(mesh.faces(f, 1)), c = find(mesh.faces(f, 2));
    parent[b] = a;
    parent[find(c)] = a;
  }
  std::vector<char> used(mesh.num_vertices(), 0);
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) used[mesh.faces(f, k)] = 1;
  std::vector<int> reps;
  std::vector<char> seen(mesh.num_vertices(), 0);
  for (int v = 0; v < static_cast<int>(mesh.num_vertices()); ++v) {
    if (!used[v]) continue;
    const int r = find(v);
    if (!seen[r]) {
      seen[r] = 1;
      reps.push_back(v);
    }
  }
  return reps;
}

}  // namespace

struct CollisionMesh::Impl {
  std::shared_ptr<Bvh> bvh;
  std::vector<int> shell_representatives;
};

CollisionMesh::~CollisionMesh() = default;

std::shared_ptr<const CollisionMesh> CollisionMesh::Create(const TriangleMesh& mesh) {
  std::shared_ptr<CollisionMesh> out(new CollisionMesh());
  out->mesh_ = mesh;
  out->impl_ = std::make_unique<Impl>();
  Aabb bounds;
  if (mesh.num_vertices() > 0) {
    bounds.min = mesh.vertices.colwise().minCoeff().transpose();
    bounds.max = mesh.vertices.colwise().maxCoeff().transpose();
  }
  out->bounds_ = bounds;
  out->impl_->bvh = internal::BuildObbrssBvh(mesh);
  out->impl_->shell_representatives = ShellRepresentatives(mesh);
  return out;
}

double TriangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(num, den);
}

double CollisionMesh::WindingNumber(const Vec3& p) const {
  double total = 0;
  for (int64_t f = 0; f < mesh_.num_faces(); ++f) {
    total += TriangleSolidAngle(mesh_.vertices.row(mesh_.faces(f, 0)).transpose() - p,
                                mesh_.vertices.row(mesh_.faces(f, 1)).transpose() - p,
                                mesh_.vertices.row(mesh_.faces(f, 2)).transpose() - p);
  }
  return total / (4.0 * M_PI);
}

Aabb TransformBounds(const Pose& X_WL, const Aabb& bounds_L) {
  const Vec3 c = X_WL * bounds_L.center();
  const Vec3 half = 0.5 * bounds_L.extent();
  const Vec3 r = X_WL.linear().cwiseAbs() * half;
  Aabb out;
  out.min = c - r;
  out.max = c + r;
  return out;
}

CollisionScene::CollisionScene() = default;
CollisionScene::~CollisionScene() = default;
CollisionScene::CollisionScene(CollisionScene&&) noexcept = default;
CollisionScene& CollisionScene::operator=(CollisionScene&&) noexcept = default;

void CollisionScene::SetTable(double size_x, double size_y, double thickness) {
  has_table_ = true;
  table_size_x_ = size_x;
  table_size_y_ = size_y;
  table_thickness_ = thickness;
}

void CollisionScene::ClearTable() { has_table_ = false; }

int CollisionScene::AddObject(std::shared_ptr<const CollisionMesh> mesh, const Pose& X_WO) {
  SCN_CHECK(mesh != nullptr);
  Object o;
  o.bounds_W = TransformBounds(X_WO, mesh->bounds());
  o.mesh = std::move(mesh);
  o.X_WO = X_WO;
  objects_.push_back(std::move(o));
  return static_cast<int>(objects_.size()) - 1;
}

Aabb CollisionScene::TableBounds() const {
  Aabb table;
  table.min = Vec3(-0.5 * table_size_x_, -0.5 * table_size_y_, -table_thickness_);
  table.max = Vec3(0.5 * table_size_x_, 0.5 * table_size_y_, 0.0);
  return table;
}

bool CollisionScene::CollidesWithTable(const CollisionMesh& query, const Pose& X_WQ) const {
  if (!has_table_) return false;
  const Aabb qb = TransformBounds(X_WQ, query.bounds());
  const Aabb table = TableBounds();
  if (!Overlaps(qb, table)) return false;
  // Fast exact answers: a vertex inside the (solid) box collides.
  const Mat3 R = X_WQ.linear();
  const Vec3 t = X_WQ.translation();
  const auto& V = query.mesh().vertices;
  for (int64_t i = 0; i < V.rows(); ++i) {
    const Vec3 p = R * V.row(i).transpose() + t;
    if (table.Contains(p)) return true;
  }
  // No vertex inside: a triangle may still cross the box (edges of the
  // table); FCL decides.
  const TableBox box = MakeTableBox(table_size_x_, table_size_y_, table_thickness_);
  return FclCollide(&box.box, box.X_WB, query.impl().bvh.get(), X_WQ);
}

bool CollisionScene::CollidesWithObject(const Object& object, const CollisionMesh& query,
                                        const Pose& X_WQ, const Aabb& query_bounds_W) const {
  if (!Overlaps(object.bounds_W, query_bounds_W)) return false;
  if (FclCollide(object.mesh->impl().bvh.get(), object.X_WO, query.impl().bvh.get(), X_WQ))
    return true;
  // No crossing triangles: collide only if one contains a shell of the other.
  const Pose X_OQ = object.X_WO.inverse() * X_WQ;
  for (int v : query.impl().shell_representatives) {
    const Vec3 p_O = X_OQ * query.mesh().vertices.row(v).transpose();
    if (object.mesh->bounds().Contains(p_O) && object.mesh->WindingNumber(p_O) > 0.5) return true;
  }
  const Pose X_QO = X_OQ.inverse();
  for (int v : object.mesh->impl().shell_representatives) {
    const Vec3 p_Q = X_QO * object.mesh->mesh().vertices.row(v).transpose();
    if (query.bounds().Contains(p_Q) && query.WindingNumber(p_Q) > 0.5) return true;
  }
  return false;
}

bool CollisionScene::CollidesWithObjects(const CollisionMesh& query, const Pose& X_WQ,
                                         int skip_object) const {
  const Aabb qb = TransformBounds(X_WQ, query.bounds());
  for (size_t k = 0; k < objects_.size(); ++k) {
    if (static_cast<int>(k) == skip_object) continue;
    if (CollidesWithObject(objects_[k], query, X_WQ, qb)) return true;
  }
  return false;
}

bool CollisionScene::Collides(const CollisionMesh& query, const Pose& X_WQ, int skip_object) const {
  return CollidesWithTable(query, X_WQ) || CollidesWithObjects(query, X_WQ, skip_object);
}

bool CollisionScene::WithinClearance(const CollisionMesh& query, const Pose& X_WQ,
                                     double clearance_m, int skip_object, bool with_table) const {
  if (with_table ? Collides(query, X_WQ, skip_object)
                 : CollidesWithObjects(query, X_WQ, skip_object))
    return true;
  if (!(clearance_m > 0)) return false;
  // Only what the query's bounds, grown by the clearance, reach can be near.
  Aabb near_W = TransformBounds(X_WQ, query.bounds());
  near_W.min -= Vec3::Constant(clearance_m);
  near_W.max += Vec3::Constant(clearance_m);
  const fcl::CollisionGeometryd* q = query.impl().bvh.get();
  if (with_table && has_table_ && Overlaps(near_W, TableBounds())) {
    const TableBox box = MakeTableBox(table_size_x_, table_size_y_, table_thickness_);
    if (FclDistance(&box.box, box.X_WB, q, X_WQ) < clearance_m) return true;
  }
  for (size_t k = 0; k < objects_.size(); ++k) {
    const Object& o = objects_[k];
    if (static_cast<int>(k) == skip_object || !Overlaps(o.bounds_W, near_W)) continue;
    if (FclDistance(o.mesh->impl().bvh.get(), o.X_WO, q, X_WQ) < clearance_m) return true;
  }
  return false;
}

namespace internal {

std::vector<int> MeshShellRepresentatives(const TriangleMesh& mesh) {
  return ShellRepresentatives(mesh);
}

std::shared_ptr<ObbrssBvh> BuildObbrssBvh(const TriangleMesh& mesh) {
  std::vector<fcl::Vector3d> vertices(mesh.num_vertices());
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) vertices[i] = mesh.vertices.row(i).transpose();
  std::vector<fcl::Triangle> triangles(mesh.num_faces());
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    triangles[f] = fcl::Triangle(mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2));
  auto bvh = std::make_shared<ObbrssBvh>();
  bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

}  // namespace internal
}  // namespace scn
