scn_add_test(scn_robot_test
  SOURCES
    kinematics_test.cc
    ik_test.cc
    link_geometry_test.cc
    self_collision_test.cc
  LIBS scn_robot)
