scn_add_test(scn_planning_test
  SOURCES
    gripper_test.cc
    grasp_sampler_test.cc
    grasp_benchmark_test.cc
    robot_query_objects_test.cc
  LIBS scn_planning)
