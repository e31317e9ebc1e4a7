// A simulated capture as core/perception takes it: the frame a driver would
// send (depth, the camera's intrinsics, its pose in the base frame B, the
// joint state at capture), for in-process tests and benchmarks; the
// planner gets the same through the driver protocol. Header-only: it names
// perception's DepthFrame, and scn_sim itself needs nothing of perception.
#pragma once

#include "core/perception/depth_to_cloud.h"
#include "core/sim/sim_types.h"

namespace scn::sim {

// X_WB: the robot base in the world (Workcell::X_WB()).
inline perception::DepthFrame ToPerceptionFrame(const DepthCapture& capture, const Pose& X_WB) {
  perception::DepthFrame f;
  f.intrinsics = capture.camera.intrinsics;
  f.depth_m = capture.image.depth;
  f.X_BC = X_WB.inverse() * capture.camera.X_WC;
  f.q = capture.state.q;
  f.finger_opening_m = capture.state.finger_width;
  return f;
}

}  // namespace scn::sim
