// Exact ground-truth collision (FCL) between triangle meshes, a table box
// and scene objects. This is the label oracle for datasets and the
// reference every checker is scored against.
#pragma once

#include <memory>
#include <vector>

#include "core/geometry/types.h"
#include "core/world/workcell_layout.h"

namespace scn {

// An immutable collision mesh: the triangle mesh in its own frame plus its
// bounding-volume hierarchy (FCL OBBRSS). Thread-safe to share.
class CollisionMesh {
 public:
  static std::shared_ptr<const CollisionMesh> Create(const TriangleMesh& mesh);
  ~CollisionMesh();

  const TriangleMesh& mesh() const { return mesh_; }
  const Aabb& bounds() const { return bounds_; }
  // Generalised winding number of p (mesh frame): ~1 inside a closed shell,
  // ~0 outside; sums over overlapping shells. O(faces).
  double WindingNumber(const Vec3& p) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  CollisionMesh() = default;
  TriangleMesh mesh_;
  Aabb bounds_;
  std::unique_ptr<Impl> impl_;
};

// A table (solid box, top face at world z = 0) and objects at fixed poses.
// Collisions include touching contact and full containment (a mesh inside
// another counts as colliding even though no triangles cross).
// Const methods are thread-safe.
class CollisionScene {
 public:
  CollisionScene();
  ~CollisionScene();
  CollisionScene(CollisionScene&&) noexcept;
  CollisionScene& operator=(CollisionScene&&) noexcept;

  // Table top centred at the world origin, size_x by size_y, extending
  // `thickness` below z = 0.
  void SetTable(double size_x, double size_y, double thickness = TableLayout().thickness_m);
  void ClearTable();
  // Adds an object; returns its index.
  int AddObject(std::shared_ptr<const CollisionMesh> mesh, const Pose& X_WO);
  int num_objects() const { return static_cast<int>(objects_.size()); }

  // True when `query` placed at X_WQ touches or penetrates the table or any
  // object.
  // skip_object >= 0 leaves that object out (a gripper at a grasp asked
  // about everything but the object it grasps).
  bool Collides(const CollisionMesh& query, const Pose& X_WQ, int skip_object = -1) const;
  // Same, against objects only (scene generation keeps objects apart).
  bool CollidesWithObjects(const CollisionMesh& query, const Pose& X_WQ,
                           int skip_object = -1) const;
  bool CollidesWithTable(const CollisionMesh& query, const Pose& X_WQ) const;
  // Collides, or nearer than clearance_m (metres) to the table or an object
  // (FCL's distance query): labels that ask for a margin, as an arm
  // executing a plan made from a one-view cloud needs one. clearance_m <= 0
  // is Collides. with_table = false leaves the table out (contact and
  // distance alike): the question of a check that tests the table itself.
  bool WithinClearance(const CollisionMesh& query, const Pose& X_WQ, double clearance_m,
                       int skip_object = -1, bool with_table = true) const;

 private:
  struct Object {
    std::shared_ptr<const CollisionMesh> mesh;
    Pose X_WO;
    Aabb bounds_W;
  };
  bool CollidesWithObject(const Object& object, const CollisionMesh& query, const Pose& X_WQ,
                          const Aabb& query_bounds_W) const;
  // The table's solid box in W.
  Aabb TableBounds() const;

  std::vector<Object> objects_;
  bool has_table_ = false;
  double table_size_x_ = 0, table_size_y_ = 0, table_thickness_ = 0;
};

// Signed solid angle of triangle (a, b, c) seen from the origin (Van
// Oosterom and Strackee); positive when the triangle winds counter-clockwise
// seen from the origin. Summed over a closed mesh and divided by 4 pi, it is
// the winding number of the origin.
double TriangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c);

// World-frame bounds of a local box moved by X_WL.
Aabb TransformBounds(const Pose& X_WL, const Aabb& bounds_L);

}  // namespace scn
