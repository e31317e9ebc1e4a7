// Collision shapes and point clouds of the Panda's links.
//
// Every shape is expressed in its own link frame L (see panda::Link; the
// right finger's frame is the left finger's rotated by pi about z, so both
// fingers share one shape). Units: metres. Two sources:
//  - BuiltIn(): compiled-in primitives, no files (the product default):
//    kLinkCollisionCapsules for link0..link7 and the hand, the published
//    finger boxes for the fingers.
//  - LoadMeshDirectory(dir): meshes laid out like ROS franka_description.
// Both carry a triangle mesh per link (the loaded mesh, or the primitives
// triangulated), which is what point sampling and mesh-based checkers use.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"

namespace scn::panda {

// A capsule: the points within `radius` of the segment p0_L-p1_L.
struct Capsule {
  Vec3 p0_L = Vec3::Zero();
  Vec3 p1_L = Vec3::Zero();
  double radius = 0;
};

// A box of full edge lengths `size`, centred at and aligned with frame Bx,
// whose pose in the link frame is X_LBx.
struct Box {
  Pose X_LBx = Pose::Identity();
  Vec3 size = Vec3::Zero();
};

// Signed distance (m) from p to the primitive: negative inside.
double SignedDistance(const Capsule& capsule, const Vec3& p_L);
double SignedDistance(const Box& box, const Vec3& p_L);

// Triangulations with outward, counter-clockwise faces. A capsule gets
// `segments` vertices around its axis (>= 3) and segments / 4 rings per cap.
TriangleMesh TriangulateCapsule(const Capsule& capsule, int segments = 24);
TriangleMesh TriangulateBox(const Box& box);

struct LinkShape {
  Link link = Link::kLink0;
  // Primitives (empty when the link comes from a mesh file).
  std::vector<Capsule> capsules;
  std::vector<Box> boxes;
  // The surface in the link frame: the loaded mesh, or the triangulated
  // primitives (one closed shell per primitive; shells overlap).
  TriangleMesh mesh_L;
  // "built-in" or the file the mesh came from.
  std::string source;

  bool has_primitives() const { return !capsules.empty() || !boxes.empty(); }
  // Signed distance to the union of the primitives (negative inside);
  // +infinity when the link has no primitives.
  double PrimitiveSignedDistance(const Vec3& p_L) const;
};

class LinkCollisionModel {
 public:
  // The compiled-in primitive model.
  static LinkCollisionModel BuiltIn();

  // Meshes from `dir`, laid out like ROS franka_description: link0 ... link7
  // and hand (required), finger (optional; otherwise the built-in finger
  // boxes are used for both fingers), each as .stl, .obj or .ply, in `dir`
  // itself, `dir`/collision or `dir`/meshes/collision (first match wins),
  // in metres and in the link frame. Errors: NotFound for a missing required
  // mesh (naming the places searched), the loader's status for an unreadable
  // one, InvalidArgument for an empty one.
  static absl::StatusOr<LinkCollisionModel> LoadMeshDirectory(const std::string& dir);

  const LinkShape& shape(Link link) const { return links_[static_cast<int>(link)]; }
  // True when the arm links came from mesh files.
  bool from_meshes() const { return from_meshes_; }

 private:
  LinkCollisionModel() = default;
  std::array<LinkShape, kNumLinks> links_;
  bool from_meshes_ = false;
};

// Points sampled once from a link's surface, for the learned checker.
struct LinkPointCloud {
  Link link = Link::kLink1;
  PointCloud points_L;             // n x 3 float32, link frame
  Vec3 centroid_L = Vec3::Zero();  // mean of points_L
};
using LinkPointClouds = std::array<LinkPointCloud, kNumLearnedLinks>;  // kLearnedLinks order

// Samples `points_per_link` points per learned link (kLearnedLinks order),
// area-weighted over the link's surface; for primitive links only the outer
// surface of the union is sampled (points buried inside another primitive are
// rejected). Deterministic for a given model, count and seed. The right
// finger's points equal the left finger's (same shape, own frame).
// InvalidArgument when points_per_link < 1.
absl::StatusOr<LinkPointClouds> SampleLinkPointClouds(const LinkCollisionModel& model,
                                                      int points_per_link = 1024,
                                                      uint64_t seed = 0);

// The learned checker's query pose of a link: its centroid frame,
// X_BQ = X_BL * Translation(centroid_L).
inline Pose LinkQueryPose(const Pose& X_BL, const Vec3& centroid_L) {
  Pose X_BQ = X_BL;
  X_BQ.translation() += X_BL.linear() * centroid_L;
  return X_BQ;
}

// Query poses of all learned links for n configurations: X_BF is the output
// of ForwardKinematicsBatch (n x kNumFrames), X_BQ (caller-owned) receives
// row-major n x kNumLearnedLinks poses in kLearnedLinks order.
void LinkQueryPoses(const Pose* X_BF, int64_t n, const LinkPointClouds& clouds, Pose* X_BQ);

}  // namespace scn::panda
