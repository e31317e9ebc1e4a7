// SIMULATION ONLY: SimControl.SimGraspHints, the given-grasps benchmark
// protocol's ground-truth grasps (core/planning/given_grasps.h), at the
// driver's edge. Split in two so that the driver's mutex is held only while
// the objects are read, not while grasps are sampled on their meshes.
#pragma once

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "core/sim/workcell.h"
#include "scn/robot/v1/robot_driver.pb.h"

namespace scn::sim_driver {

// One requested object as the workcell has it now.
struct GraspHintTarget {
  int id = -1;
  std::shared_ptr<const ObjectModel> model;  // null: held or fallen, no grasps
  Pose X_WO = Pose::Identity();
  // The table top the grasps must clear (W: top at z = 0; far below when
  // the scene has no table).
  double table_z_W = 0;
};

// Under the driver's lock: the requested objects. InvalidArgument for no
// ids, more than 30, or options out of range (nothing read); NotFound for
// an id the scene does not have.
absl::Status CollectGraspHintTargets(const sim::Workcell& workcell,
                                     const robot::v1::SimGraspHintsRequest& request,
                                     std::vector<GraspHintTarget>* targets);

// Without the lock: grasps on each target's true mesh, seeded per object
// (request seed mixed with the id), in the request's order. An object asked
// again at the same pose with the same seed and options is answered from a
// small cache (the planner asks at every perception; sampling on a mesh
// takes tens of milliseconds). Thread-safe.
absl::Status SampleGraspHints(const std::vector<GraspHintTarget>& targets,
                              const robot::v1::SimGraspHintsRequest& request,
                              robot::v1::SimGraspHintsResponse* response);

}  // namespace scn::sim_driver
