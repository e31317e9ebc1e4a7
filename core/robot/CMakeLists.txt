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
# Batched calls spread large batches over OpenMP threads when available.
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(scn_robot PRIVATE OpenMP::OpenMP_CXX)
endif()
