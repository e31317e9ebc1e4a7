# Franka Panda: kinematics, inverse kinematics, link collision shapes and
# point clouds, capsule self-collision. All robot data is compiled in.
add_library(scn_robot
  panda_model.cc
  kinematics.cc
  ik.cc
  link_geometry.cc
  self_collision.cc
)
target_link_libraries(scn_robot
  PUBLIC scn_geometry scn_common
  PRIVATE scn_warnings)
