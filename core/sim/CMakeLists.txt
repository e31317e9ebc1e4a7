# The simulated Franka workcell: scene, kinematic execution with dense FCL
# checking, gripper and release rules, depth capture, metrics. No gRPC.
add_library(scn_sim
  workcell.cc
  motion.cc
  gripper.cc
  render.cc
  internal/bodies.cc
)
target_link_libraries(scn_sim
  PUBLIC scn_world scn_robot scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_warnings fcl absl::strings)
