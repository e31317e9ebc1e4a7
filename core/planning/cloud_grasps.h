// Antipodal grasp candidates for the Franka gripper on an observed point
// cloud (points and normals, e.g. a segmented object from a depth image),
// before any collision model is asked.
//
// A point p1 is drawn at random; among the points within the gripper's
// width range of it (a voxel hash, cell = max_width) one p2 is drawn whose
// pair is antipodal: with the contact axis a = (p2 - p1) / |p2 - p1|, the
// closing force at p1 (+a) lies within the friction cone about -n1 and the
// one at p2 (-a) within the cone about -n2 (outward normals; with
// oriented_normals = false either sign of a normal is accepted). The hand's
// y axis goes along a; approach_angles approach axes (hand z) evenly spaced
// about a from a random start are tried. An approach is dropped when it
// points upward by more than max_approach_elevation_deg (a hand coming from
// below), when the gripper (its surface cloud, at `opening`) at the grasp or
// at the pre-grasp (pregrasp_offset back along the approach) reaches below
// the table plane z = table_z + table_clearance, or when the target's own
// points fall inside the hand's or a finger's box at every standoff tried
// (the TCP at the contacts' midpoint, then backed off in standoff_step steps
// up to max_standoff: the points between the pads are the grasp, those in
// the palm or the fingers a collision with the target), or anywhere on the
// straight approach from the pre-grasp (sweep_target). With
// predict_pad_contacts a standoff is kept only when the points the pads
// will first touch make an antipodal grasp themselves.
//
// Frames: everything in the robot base frame B; X_BH is the hand pose (see
// gripper.h: approach along hand +z, fingers closing along hand y, TCP
// kTcpOffset ahead of H). Units: metres, degrees where named.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/planning/grasp_sampler.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

struct CloudGraspOptions {
  int num_candidates = 200;       // candidates wanted
  int max_attempts = 0;           // points p1 tried; 0: 20 * num_candidates
  double friction_cone_deg = 20;  // half-angle; wider than the mesh sampler's 15 for noisy normals
  double min_width = 0.005;       // m
  double max_width = 0.075;       // m: the opening less a 5 mm clearance
  bool oriented_normals = true;   // normals point out of the object (PCL's toward the camera)
  int approach_angles = 8;        // approaches tried per contact pair
  int approaches_per_pair = 2;    // kept per pair, at most
  double max_approach_elevation_deg = 0;  // 0: horizontal or downward approaches only
  double opening = panda::kMaxOpening;    // the fingers' opening while approaching (m)
  double pregrasp_offset = 0.1;           // m back along the approach
  double table_z = 0;                     // table plane height in B (m)
  double table_clearance = 0.005;         // m the gripper must stay above it
  // Contacts lower than this above table_z + table_clearance are not tried:
  // a top-down hand's pads reach kPadReach below the TCP, and every other
  // allowed approach reaches lower (an object's hidden bottom, inferred on
  // the table, is never a contact).
  double min_contact_height = kPadReach;  // m
  // The approach circle's angles start at the most downward approach about
  // the closing axis (straight down for a level axis) instead of a random
  // angle: low objects leave little room beside a top-down hand, and eight
  // evenly spaced angles from a random start miss vertical by up to 22.5
  // degrees.
  bool downward_first = false;
  double standoff_step = 0.005;           // m
  double max_standoff = kPadReach;        // m
  // The first contact is drawn from the first `measured_points` rows only
  // (0: from every row). Pass the count of measured points when the cloud
  // ends with an inferred surface (perception's shape completion): an
  // inferred face's normal is a guess, and two guesses make no grasp, so
  // one contact always has a normal the camera saw.
  int64_t measured_points = 0;
  // The target's points are kept out of the palm and fingers all along the
  // approach (the boxes swept back to the pre-grasp), not only at the grasp.
  bool sweep_target = true;
  // Judge a grasp by where the pads will first touch the cloud as the
  // fingers close (each finger the least travel to a point in one of its
  // boxes' footprints), not by the sampled pair: a curved or bevelled side
  // meets the pad before the sampled point does, and the simulated (and a
  // real) grasp fails on the normal it meets. The touched points must face
  // their fingers within the cone and one of them be measured; width is
  // then the predicted closing width. Off by default: on the rearrangement
  // benchmark it cost more grasps (objects left without a candidate) than
  // the misses it saved (docs/planning.md, "Contacts by command").
  bool predict_pad_contacts = false;
  // Points within this much more travel than a finger's first touch may be
  // what the pad meets (m; 0: the first touch alone): the grasp's
  // antipodal_angle is the worst of theirs, which ranks it (grasp
  // selection's antipodal term). The true surface's outermost point is
  // known to a few millimetres only, and at an edge the pad meets the face
  // beyond it.
  double touch_tolerance = 0.003;
  // When the second contact is inferred, the hand moves along the closing
  // axis toward it until the measured contact's pad is this close (m; 0:
  // centred on the contacts), the hand's centre staying 5 mm inside p2.
  // The fingers close on their own, each to its contact or to the centre.
  // The open finger on the guessed side is what met the target on the way
  // in (completion places the hidden side to about a centimetre): on 30
  // benchmark scenes this cut robot-object contacts from 124 to 80 with the
  // same objects grasped (docs/planning.md, "Contacts by command").
  double measured_side_clearance = 0.005;
  // With the scene's points (SampleCloudGrasps' `scene`): a candidate is
  // dropped when a finger, closing from `opening`, would meet a scene point
  // before the target's (each finger's least travel to a point in its
  // boxes' footprints). Closing on a neighbour holds nothing (the
  // simulator's "the fingers touched different objects"), and the open
  // gripper checked against the scene is free of it: the neighbour is in
  // the fingers' way, not in them. On: it placed more or as many for every
  // checker on 30 scenes declared in advance (docs/benchmarks.md, "Fingers
  // that close on a neighbour").
  bool closing_clear_of_scene = true;
};

struct CloudGrasp {
  Pose X_BH = Pose::Identity();  // the grasp
  Pose X_BH_pregrasp = Pose::Identity();
  double width = 0;            // |p2 - p1|, m
  double standoff = 0;         // m the contacts' midpoint lies ahead of the TCP
  // rad, the larger of the two cone angles (with predict_pad_contacts the
  // worst of the points within touch_tolerance of the touches: may exceed
  // the cone, which bounds the touches themselves)
  double antipodal_angle = 0;
  // The sampled antipodal pair the candidate came from (the TCP sits
  // `standoff` behind their midpoint, or beside it with
  // measured_side_clearance).
  Vec3 contact1_B = Vec3::Zero(), contact2_B = Vec3::Zero();
  // Where the left (hand +y) and right pads first touch the cloud when
  // closing (predict_pad_contacts; else the sampled pair: the left pad at
  // contact2, the right at contact1).
  Vec3 touch1_B = Vec3::Zero(), touch2_B = Vec3::Zero();
  // A touched point (the sampled second contact without prediction) lies on
  // the inferred surface (a row at or past measured_points): its place and
  // normal are a guess.
  bool inferred_contact = false;
  // Each touched point's own flag (with prediction; inferred_contact is
  // their or).
  bool touch1_inferred = false, touch2_inferred = false;
};

// Where the sampler's tries went, for a caller to say why a target got no
// candidate: first contacts drawn, those too low for any pad to reach,
// those with no antipodal partner within the opening, the pairs kept; then
// per pair's approach tried, those from below, those with the gripper below
// the table plane at every standoff, those with the target's points in the
// palm, a finger or the swept approach at every standoff (the table passed
// at one at least).
struct CloudGraspStats {
  int64_t first_contacts = 0, too_low = 0, no_partner = 0, pairs = 0;
  int64_t approaches = 0, from_below = 0, below_table = 0, into_target = 0;
  // Approaches whose standoffs free of the target would all close on a
  // scene point first (closing_clear_of_scene).
  int64_t closes_on_scene = 0;
};

// The target's neighbours for closing_clear_of_scene: n x 3 float in B
// (the scene without the target and the table).
struct ScenePoints {
  const float* points_B = nullptr;
  int64_t n = 0;
};

// Up to options.num_candidates candidates on the cloud (points_B and
// normals_B: n x 3 row-major float; normals need not be unit).
// `gripper_cloud_H`: the gripper's surface points in H at `opening` (m x 3,
// SampleGripperCloud), used for the table test. InvalidArgument for n < 2,
// measured_points outside [0, n],
// non-finite values, a zero normal, an empty gripper cloud or bad options.
// Deterministic in its inputs and seed.
absl::StatusOr<std::vector<CloudGrasp>> SampleCloudGrasps(
    const float* points_B, const float* normals_B, int64_t n, const PointCloud& gripper_cloud_H,
    const CloudGraspOptions& options, uint64_t seed, CloudGraspStats* stats = nullptr,
    const ScenePoints* scene = nullptr);

}  // namespace scn::planning
