// Pictures of the planner's decisions drawn over what the camera saw:
// perception's pixel labels as the background, and 3-D things projected
// through the same camera (X_BC, intrinsics): the MPPI rollouts' TCP paths
// (grey, colliding tails dropped), the executed plan's (red), the grasp
// candidates' or the chosen grasp's gripper (green), the goal TCPs
// (yellow). For people reading a run; nothing here feeds back into the
// plan.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/common/png_writer.h"
#include "core/geometry/types.h"
#include "core/planning/grasp_selection.h"
#include "core/planning/mppi.h"
#include "core/world/camera.h"

namespace scn::planner {

struct PictureLayer {
  std::vector<Vec3> points_B;
  std::array<uint8_t, 3> color{0, 0, 0};
  int radius = 1;        // pixels of each dot
  bool polyline = false; // join consecutive points with lines
};

// Projects and draws every layer onto a copy of `background` (same size as
// the intrinsics, or it is returned unchanged).
RgbImage DrawLayers(const RgbImage& background, const CameraIntrinsics& intrinsics,
                    const Pose& X_BC, const std::vector<PictureLayer>& layers);

// The TCP paths of an MPPI call: every sampled rollout up to its first
// colliding waypoint (one polyline each), and the executed trajectory.
std::vector<PictureLayer> MppiLayers(const planning::MppiPlanner& mppi,
                                     const planning::MppiResult& result,
                                     const panda::JointVector& q0);

// The gripper cloud (in H) at each grasp's pose; the first `highlight`
// grasps drawn bold.
std::vector<PictureLayer> GraspLayers(const PointCloud& gripper_H,
                                      const std::vector<planning::GraspPlan>& plans,
                                      int highlight);

}  // namespace scn::planner
