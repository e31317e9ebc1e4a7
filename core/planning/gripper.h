// The Franka hand with its two fingers as one rigid body, for grasp
// planning and grasp collision checks.
//
// Frames: H is the hand frame (panda::Link::kHand, the frame forward
// kinematics calls Frame::kHand). A grasp pose is X_MH, the hand pose in the
// model / world frame. The approach axis is hand +z; the fingers close along
// hand y (the left finger on +y, the right on -y); the tool centre point T
// sits panda::kTcpOffset (0.1034 m) along +z, between the finger pads.
// Units: metres.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/link_geometry.h"
#include "core/world/collision.h"

namespace scn::planning {

class Gripper {
 public:
  // The hand and both fingers of `model` at `opening` (total distance
  // between the finger pads, metres, in [0, panda::kMaxOpening]); the finger
  // frames come from the arm's forward kinematics. InvalidArgument for an
  // opening outside that range or a model with an empty hand or finger mesh.
  static absl::StatusOr<Gripper> Create(
      const panda::LinkCollisionModel& model = panda::LinkCollisionModel::BuiltIn(),
      double opening = panda::kMaxOpening);

  // Hand, left finger and right finger meshes concatenated (several closed
  // shells that may overlap), in H.
  const TriangleMesh& mesh_H() const { return mesh_H_; }
  // The same mesh with its FCL hierarchy, for CollisionScene queries.
  const std::shared_ptr<const CollisionMesh>& collision() const { return collision_; }
  double opening() const { return opening_; }
  // Finger frames and the TCP in H.
  const Pose& X_HLeftFinger() const { return X_HL_; }
  const Pose& X_HRightFinger() const { return X_HR_; }
  static Pose X_HT();

 private:
  friend PointCloud SampleGripperCloud(const Gripper& gripper, int n, uint64_t seed, double pad_m);
  Gripper() = default;

  // One rigid part (hand or finger): its shape and its placement in H.
  struct Part {
    panda::LinkShape shape;
    Pose X_HP;
  };
  TriangleMesh mesh_H_;
  std::shared_ptr<const CollisionMesh> collision_;
  double opening_ = 0;
  Pose X_HL_ = Pose::Identity(), X_HR_ = Pose::Identity();
  std::vector<Part> parts_;
};

// n points on the gripper's outer surface in H (row-major n x 3 float32),
// area-weighted; points buried inside another part, or inside another
// primitive of the same part, are rejected and redrawn. Deterministic in
// (gripper, n, seed). No rows when n <= 0.
//
// pad_m > 0 moves every point pad_m (metres) out along its face's outward
// normal: the surface of the gripper grown by a clearance, so a collision
// check of the cloud asks "nearer than pad_m" instead of "touching". Points
// the move would put inside another part (at seams) are redrawn.
PointCloud SampleGripperCloud(const Gripper& gripper, int n, uint64_t seed, double pad_m = 0);

// The exact table test of a gripper cloud: true when every point of cloud_H
// placed by X_BH lies at or above height z_min (the table plane plus any
// clearance) in B.
bool AboveTable(const PointCloud& cloud_H, const Pose& X_BH, double z_min);

}  // namespace scn::planning
