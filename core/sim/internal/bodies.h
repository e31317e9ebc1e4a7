// Ground-truth geometry of the workcell for FCL: one Body per robot link
// and per object model, penetration depths and nearest points. Internal:
// only core/sim .cc files include it (it exposes FCL types).
#pragma once

#include <memory>
#include <vector>

#include "core/robot/link_geometry.h"
#include "core/sim/sim_types.h"
#include "core/world/collision.h"
#include "core/world/internal/fcl_bvh.h"

namespace scn::sim::internal {

struct Body {
  std::shared_ptr<const CollisionMesh> mesh;  // mesh, bounds, winding number
  std::shared_ptr<scn::internal::ObbrssBvh> bvh;
  std::vector<int> shell_representatives;
  double radius = 0;  // largest vertex distance from the body frame origin (m)
};
std::shared_ptr<const Body> MakeBody(const TriangleMesh& mesh);

// Penetration depth (m, > 0) of two bodies at their world poses, or a value
// <= 0 when they do not touch. Crossing triangles give FCL's deepest contact
// (64 contacts at most); a body wholly inside the other (no crossing) gives
// the distance between the surfaces, a lower bound of the depth.
double Penetration(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb);
// Against the table box: the deepest body vertex inside the box (distance
// to the box's nearest face), or FCL's contact depth when only edges cross.
double TablePenetration(const Body& a, const Pose& X_Wa, const TableSpec& table);
bool Touches(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb);
bool TouchesTable(const Body& a, const Pose& X_Wa, const TableSpec& table);

// Nearest points between two separate bodies (world frame) and the index of
// b's triangle that holds its nearest point.
struct Nearest {
  double distance = 0;
  Vec3 p_a_W = Vec3::Zero(), p_b_W = Vec3::Zero();
  int triangle_b = -1;
};
Nearest NearestPoints(const Body& a, const Pose& X_Wa, const Body& b, const Pose& X_Wb);
// Indices of b's triangles that cross a at the given poses (FCL's triangle
// pairs, at most max_pairs of them; each index once). Empty when they do
// not cross.
std::vector<int> CrossingTrianglesOfB(const Body& a, const Pose& X_Wa, const Body& b,
                                      const Pose& X_Wb, int max_pairs);
// Outward unit normal of triangle f of the body, in the world frame.
Vec3 FaceNormal_W(const Body& body, const Pose& X_Wb, int f);

// The robot's links, panda::Link order.
class Bodies {
 public:
  explicit Bodies(const panda::LinkCollisionModel& model);
  const Body& link(int l) const { return *links_[l]; }

 private:
  std::vector<std::shared_ptr<const Body>> links_;
};

}  // namespace scn::sim::internal
