// A geometric antipodal grasp sampler for the Franka gripper on a closed
// triangle mesh (every shell closed and outward-facing, as the shape library
// and the collision oracle assume).
//
// A surface point p1 with outward face normal n1 is drawn area-weighted; a
// ray from p1 along -n1 through the solid finds the opposite contact p2
// (where the ray leaves the solid, overlapping shells counted) with outward
// normal n2. The pair is accepted when both -n1 and n2 lie within the
// friction cone of the contact axis a = (p2 - p1) / |p2 - p1| and the width
// |p2 - p1| fits the gripper. The hand's y axis goes along a; then, like
// GPD and Dex-Net, only grasps free of the grasped object are kept:
// approach_angles approach axes (hand z) evenly spaced about a from a random
// start are tried in turn, and for each the TCP starts at the contacts'
// midpoint c and backs off along -approach in standoff_step steps up to
// max_standoff (by default the pads' reach past the TCP, so c stays between
// the pads); the first standoff at which the gripper is free of the object
// alone (FCL, CollisionScene) gives the grasp, and the first
// approaches_per_contact angles that have one are kept. A pair none of
// whose angles works is rejected. The gripper is checked at its own
// opening, not at the grasp width: the benchmark passes the gripper it
// labels with (fully open by default), so a grasp free here is free of its
// object in the labels too. Nothing else (table, other objects) is looked
// at: that is for the caller.
//
// Frames: everything is in the mesh frame O; X_OH is the hand pose in O (see
// gripper.h for H). Units: metres, radians where stated.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/planning/gripper.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

// How far the grasp pads (panda::kFingerBoxes[3]) reach past the TCP along
// the approach axis (hand +z), m (about 9.5 mm): a contact midpoint up to
// this far ahead of the TCP still lies between the pads.
inline constexpr double kPadReach = panda::kFingerOriginZ + panda::kFingerBoxes[3].center[2] +
                                    0.5 * panda::kFingerBoxes[3].size[2] - panda::kTcpOffset;

struct Grasp {
  Pose X_OH = Pose::Identity();    // hand pose in the mesh frame O
  double width = 0;                // |p2 - p1|, m
  double standoff = 0;             // m: the contacts' midpoint lies this far ahead of the TCP
  Vec3 contact1_O = Vec3::Zero();  // p1 (the sampled point)
  Vec3 contact2_O = Vec3::Zero();  // p2 (where the ray leaves the solid)
};

struct AntipodalSamplerOptions {
  int num_grasps = 100;                   // grasps wanted
  int max_attempts = 0;                   // surface points tried; 0: 50 * num_grasps
  double friction_cone_deg = 15;          // half-angle of the friction cone, degrees
  double max_width = panda::kMaxOpening;  // widths must be below this and the opening (m)
  double min_width = 0.0;                 // and above this (m)
  int approach_angles = 8;                // approach angles tried per contact pair
  int approaches_per_contact = 1;         // free grasps kept per pair (the first found)
  double standoff_step = 0.005;           // m between the standoffs tried
  double max_standoff = kPadReach;        // m, the last standoff tried
};

// Up to options.num_grasps grasps on `mesh_O`, each free of the mesh for
// `gripper` (fewer when the attempts run out, none for a mesh too wide to
// hold anywhere). Deterministic in (mesh, gripper, options, seed).
// InvalidArgument for an empty mesh or bad options (num_grasps < 0,
// max_attempts < 0, cone outside [0, 90) degrees, max_width <= min_width,
// approach_angles < 1, approaches_per_contact outside [1, approach_angles],
// standoff_step <= 0, max_standoff negative or not finite, more than 1000
// standoff steps). O(faces) per attempt plus up to approach_angles *
// (max_standoff / standoff_step + 2) FCL queries per antipodal pair.
// Thread-safe: concurrent calls may share the gripper.
absl::StatusOr<std::vector<Grasp>> SampleAntipodalGrasps(const TriangleMesh& mesh_O,
                                                         const Gripper& gripper,
                                                         const AntipodalSamplerOptions& options,
                                                         uint64_t seed);

// The same with the built-in gripper fully open (Gripper::Create()).
absl::StatusOr<std::vector<Grasp>> SampleAntipodalGrasps(const TriangleMesh& mesh_O,
                                                         const AntipodalSamplerOptions& options,
                                                         uint64_t seed);

// The hand pose whose TCP sits at `center_O`, fingers closing along
// `axis_O` (hand y) and approaching along `approach_O` (hand z); approach_O
// is made orthogonal to axis_O first (both need not be unit, must not be
// parallel).
Pose GraspPose(const Vec3& center_O, const Vec3& axis_O, const Vec3& approach_O);

// The pose `offset` metres back along the approach axis (hand -z) of X_OH:
// the pre-grasp of a grasp.
Pose PreGraspPose(const Pose& X_OH, double offset);

}  // namespace scn::planning
