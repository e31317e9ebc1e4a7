// The given-grasps benchmark protocol (SIMULATION ONLY): the paper's
// simulation hands its planner antipodal grasps sampled on the target's
// true mesh and the target's segmentation mask, so that a benchmark row
// measures the collision checker apart from grasp perception. Both halves
// of the protocol live here:
//  - the harness's half (the simulated driver): SampleTrueMeshGrasps, grasps
//    on an object's true mesh at its pose, free of that object alone at the
//    grasp and along the straight approach from the pre-grasp (the
//    approach's first and last poses and approach_checks between);
//  - the planner's half: GivenGraspsInBase and KeepReachableFromAbove, the
//    same grasps as grasp selection's candidates, dropped by the geometric
//    rules the cloud sampler applies to its own (no approach from below, the
//    gripper above the perceived table plane at the grasp and the
//    pre-grasp).
// Nothing here asks a collision checker: grasp selection scores every
// candidate that survives against the scene (gripper poses, IK, the arm),
// as it does its own (grasp_selection.h).
//
// Frames: W the simulator's world, B the robot base, O an object's frame,
// H the hand (gripper.h). Units: metres.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/planning/cloud_grasps.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

// One ground-truth grasp in W.
struct GivenGrasp {
  Pose X_WH = Pose::Identity();    // the hand (approach hand +z, closing along hand y)
  double width = 0;                // m, between the contacts
  double standoff = 0;             // m, the contacts' midpoint ahead of the TCP
  Vec3 contact1_W = Vec3::Zero();  // the sampled contact
  Vec3 contact2_W = Vec3::Zero();  // where the ray left the solid
};

struct TrueMeshGraspOptions {
  int num_grasps = 100;                 // grasps wanted, [0, 1000]
  double opening = panda::kMaxOpening;  // the fingers' opening while approaching, (0, 0.08] m
  double pregrasp_offset = 0.1;         // m back along the approach, [0, 0.3]
  int approach_checks = 4;              // gripper poses tested between grasp and pre-grasp
  // Only grasps an arm beside the table can use, by the cloud sampler's
  // geometric rules (cloud_grasps.h) against the true table top z =
  // table_z_W: the approach (hand z) at most max_approach_elevation_deg
  // upward, the gripper at the grasp and the pre-grasp table_clearance
  // above the top. Without this, about nine in ten mesh grasps of an
  // object on a table come from below or through the table, and the
  // planner drops them. The mesh sampler is asked for `oversample` times
  // num_grasps (at most 4 approaches per contact pair) to find them.
  bool usable_on_table = true;
  double table_z_W = 0;            // m
  double table_clearance = 0.005;  // m
  double max_approach_elevation_deg = 0;
  int oversample = 8;  // [1, 20]
};

// Up to options.num_grasps grasps on `mesh_O` placed at X_WO (fewer when the
// mesh sampler finds fewer, or the approach meets the object), each free of
// the object at the grasp, at the pre-grasp and at approach_checks poses
// between (and usable on the table, with usable_on_table). Deterministic in
// its inputs and seed. InvalidArgument for an empty mesh or options
// outside the ranges above.
absl::StatusOr<std::vector<GivenGrasp>> SampleTrueMeshGrasps(const TriangleMesh& mesh_O,
                                                             const Pose& X_WO,
                                                             const TrueMeshGraspOptions& options,
                                                             uint64_t seed);

// The given grasps as grasp-selection candidates in B (X_BW: the world in
// the base frame), each with its pre-grasp pregrasp_offset back along the
// approach. The ground truth says nothing about the friction cone angle
// beyond the mesh sampler's 15 degrees: antipodal_angle is 0, and no
// contact is inferred.
std::vector<CloudGrasp> GivenGraspsInBase(const std::vector<GivenGrasp>& grasps_W, const Pose& X_BW,
                                          double pregrasp_offset);

// The candidates SampleCloudGrasps would have kept by its geometric rules:
// those approaching from below more than sampler.max_approach_elevation_deg,
// or whose gripper (gripper_cloud_H, at the approach opening) reaches below
// sampler.table_z + sampler.table_clearance at the grasp or the pre-grasp,
// are dropped. Order kept.
std::vector<CloudGrasp> KeepReachableFromAbove(const std::vector<CloudGrasp>& candidates_B,
                                               const PointCloud& gripper_cloud_H,
                                               const CloudGraspOptions& sampler);

}  // namespace scn::planning
