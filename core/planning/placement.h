// Placement selection for a held object: where to put it down.
//
// num_samples object positions are drawn uniformly over the placement zone
// (x, y; default the table less an edge margin) at heights from the one the
// object rested at up to max_lift above it, dropping those within
// min_distance (x-y) of the object's current place; the object keeps the
// orientation it has in the hand. The samples are sorted by height and
// checked in ONE ScoreObjectPoses call (the held object alone against the
// scene); the lowest max_candidates free ones get IK for the hand pose that
// puts the object there (the current grasp, X_BH = X_BO * X_HO^-1), from
// the current configuration and num_random_seeds random ones; every
// distinct solution is checked in ONE ScoreConfigurations call with the
// object attached; the collision-free ones are returned lowest first (ties:
// nearest to the current configuration).
//
// Frames: B the robot base, H the hand, O the held object's cloud frame.
// Units: metres, radians.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/thresholds.h"
#include "core/robot/ik.h"
#include "core/world/workcell_layout.h"

namespace scn::planning {

// The table top in B: centre of its top face and its size (m), by default
// the workcell layout's seen from its base (the planner places it from the
// driver's base pose: planner/config.h ApplyRobotBase).
struct Table {
  Vec3 center_B = DefaultWorkcellLayout().TableCenter_B();
  double size_x = DefaultWorkcellLayout().table.size_x_m;
  double size_y = DefaultWorkcellLayout().table.size_y_m;
};

struct PlacementOptions {
  Table table;
  // The zone, x-y in B; when lower >= upper in either axis the table less
  // edge_margin is used.
  double zone_x_min = 0, zone_x_max = 0, zone_y_min = 0, zone_y_max = 0;
  double edge_margin = 0.05;  // m
  int num_samples = 10000;
  double min_distance = 0.25;  // m from the current place (x-y)
  double max_lift = 0.3;       // m above the resting height
  int max_candidates = 100;    // lowest free samples given to IK
  int num_random_seeds = 4;    // IK seeds besides the current configuration
  int max_results = 20;
  double same_solution = 1e-3;  // rad: IK solutions closer than this are one
  // With a PlacementScene: free samples whose held object (a disc of its
  // radius in x-y) keeps at least this far from every scene point are
  // tried and returned first, each group lowest first (0: height alone).
  // Objects set down against a neighbour touch it on the way and merge
  // with it in the next view.
  // 3 cm: chosen on the protocol's choosing set and confirmed on 30
  // further scenes declared in advance (docs/benchmarks.md, "Placements
  // clear of the scene").
  double clearance_m = 0.03;
  // Thresholds, in (0, 1]: of the object-pose samples (the held object
  // alone; Thresholds::object_pose) and of the arm-and-object check at the
  // IK solutions (a robot configuration query like MPPI's, which must
  // accept the goal it is given; Thresholds::configuration). Unset:
  // SelectPlacements refuses.
  double object_pose_threshold = kUnsetThreshold;
  double configuration_threshold = kUnsetThreshold;
  panda::IkOptions ik = [] {
    panda::IkOptions o;
    o.max_restarts = 0;  // the random seeds are the restarts
    return o;
  }();
};

struct Placement {
  Pose X_BO = Pose::Identity();  // where the object goes
  panda::JointVector q = panda::JointVector::Zero();
  double probability = 0;  // the arm-and-object check's
  bool clear = false;      // keeps clearance_m from the scene (with a PlacementScene)
};

// What the clearance rule keeps clear of: the scene's points (n x 3 in B,
// the table's left out) and the held object's radius about its frame O.
struct PlacementScene {
  const float* points_B = nullptr;
  int64_t n = 0;
  double object_radius_m = 0;
};

struct PlacementStats {
  int samples = 0;
  int object_free = 0;
  int ik_solutions = 0;
  int free = 0;
  int clear = 0;  // free samples with clearance_m to the scene
};

// `X_BO_rest`: the object's pose when it was picked (its resting height and
// current place); `X_HO`: the object in the hand; `opening`: the fingers'
// opening while holding it. InvalidArgument for bad options or inputs.
absl::StatusOr<std::vector<Placement>> SelectPlacements(
    const ConfigurationScorer& scorer, const panda::JointVector& q_now, const ObjectHandle& held,
    const Pose& X_HO, const Pose& X_BO_rest, double opening, const PlacementOptions& options,
    uint64_t seed, PlacementStats* stats = nullptr, const PlacementScene* scene = nullptr);

}  // namespace scn::planning
