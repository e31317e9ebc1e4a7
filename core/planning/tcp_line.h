// Straight moves of the Panda's TCP: the approach to a grasp, the lift and
// the retreat. A joint-space chord between two IK solutions bows away from
// the line between their TCPs; these follow the line itself.
//
// Frames: B the robot base; delta_B in B. Units: metres, radians.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

// n configurations whose TCP lies on the line from its pose at q to that
// pose moved by delta_B, orientation kept: waypoint k is the IK of the
// point k/n along, seeded by waypoint k-1. NotFound when a point has no IK
// within 0.3 rad (every joint) of the waypoint before it (a joint at its
// limit leaves only solutions a wrist turn away); `solved` then gets the
// waypoints before it.
absl::StatusOr<std::vector<panda::JointVector>> StraightTcpLine(
    const panda::JointVector& q, const Vec3& delta_B, int n,
    std::vector<panda::JointVector>* solved = nullptr);

// n configurations evenly along the joint-space chord from q_from
// (excluded) to q_to (included): straight at the TCP at both ends only.
std::vector<panda::JointVector> JointChord(const panda::JointVector& q_from,
                                           const panda::JointVector& q_to, int n);

// The line as far as it has IK (all n waypoints, or fewer when it is cut
// short: `cut_short` then says why); when not even its first waypoint has
// IK, the joint-space chord from q to the end's IK (seeded by q, without
// restarts). NotFound when neither exists.
absl::StatusOr<std::vector<panda::JointVector>> TcpLineOrChord(const panda::JointVector& q,
                                                               const Vec3& delta_B, int n,
                                                               std::string* cut_short = nullptr);

}  // namespace scn::planning
