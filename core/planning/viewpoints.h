// Where the wrist camera looks from for a second view of a target (the
// rule the planner's --views follows).
//
// The external camera sees the faces of an object that turn toward it; an
// antipodal grasp closes on a pair of opposite faces, one of which it never
// sees. View k of a target puts the wrist camera distance_m from the
// target's centroid, elevation_rad above the horizontal, on the side away
// from the external camera: at the azimuth of the external camera's line of
// sight through the centroid (horizontal in B), turned by
// k-th entry of {0, +spread, -spread, +2 spread, -2 spread, ...}. The camera
// looks at the centroid with its image x axis horizontal; the hand follows
// from the camera's mount (X_HC), tried at four rolls about the optical
// axis (0, pi, pi/2, -pi/2) since the camera sits beside the hand axis. Every
// roll with an IK solution (seeded at the current configuration) is a goal
// for the planner's MPPI reach, which checks the path like any reach.
//
// Frames: B the robot base (z up), H the hand, C the camera (OpenCV).
// Units: metres, radians.
#pragma once

#include <vector>

#include "core/geometry/types.h"
#include "core/robot/ik.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

struct ViewpointOptions {
  double distance_m = 0.40;    // camera to the centroid: the wrist depth stream's sweet spot
  double elevation_rad = 0.9;  // about 52 deg: sees the far side and the top
  double spread_rad = 0.8;     // azimuth between successive views (about 46 deg)
  panda::IkOptions ik = [] {
    panda::IkOptions o;
    o.max_restarts = 20;
    return o;
  }();
};

// The camera pose X_BC of view `k` (>= 0) of a target at centroid_B seen by
// an external camera at camera_B.
Pose ViewpointCamera_B(const Vec3& centroid_B, const Vec3& camera_B, int k,
                       const ViewpointOptions& options = {});

// The configurations that put the wrist camera (mounted at X_HC on the
// hand) at view k, one per roll with an IK solution; empty when none has.
std::vector<panda::JointVector> ViewpointConfigurations(const Vec3& centroid_B,
                                                        const Vec3& camera_B, int k,
                                                        const Pose& X_HC,
                                                        const panda::JointVector& q_seed,
                                                        const ViewpointOptions& options = {});

}  // namespace scn::planning
