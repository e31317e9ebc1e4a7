# The simulated workcell's rules on hand-made scenes.
scn_add_test(scn_sim_test
  SOURCES
    grasp_test.cc
    motion_test.cc
    release_test.cc
    workcell_test.cc
  LIBS scn_sim scn_world scn_robot scn_geometry)
