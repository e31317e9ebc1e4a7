// The state of a running motion (shared by the workcell's .cc files).
#pragma once

#include <vector>

#include "core/sim/workcell.h"

namespace scn::sim {

struct Workcell::Motion {
  std::vector<Waypoint> waypoints;
  double velocity_scale = 1;
  int index = 0;
  double carry_s = 0;                                         // time not yet a whole tick
  panda::JointVector unchecked = panda::JointVector::Zero();  // |dq| since the last check
};

}  // namespace scn::sim
