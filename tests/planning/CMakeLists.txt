scn_add_test(scn_planning_test
  SOURCES
    gripper_test.cc
    grasp_sampler_test.cc
    robot_query_objects_test.cc
    policy_transition_test.cc
  LIBS scn_planning)
# The rearrangement planning algorithms against fake scorers (planning_fakes.h).
scn_add_test(scn_planning_algorithms_test
  SOURCES
    configuration_scorer_test.cc
    mppi_test.cc
    cloud_grasps_test.cc
    grasp_selection_test.cc
    placement_test.cc
    thresholds_test.cc
    rearrangement_policy_test.cc
    tcp_line_test.cc
    learned_planning_test.cc
    table_plane_scorer_test.cc
  LIBS scn_planning)
target_include_directories(scn_planning_algorithms_test PRIVATE ${PROJECT_SOURCE_DIR})
# The recording scorer and its query log (the planner's questions on disk).
scn_add_test(scn_recording_scorer_test
  SOURCES recording_scorer_test.cc timing_scorer_test.cc
  LIBS scn_planning)
target_include_directories(scn_recording_scorer_test PRIVATE ${PROJECT_SOURCE_DIR})
# The given-grasps protocol's grasps on true meshes, judged by a real checker.
scn_add_test(scn_given_grasps_test
  SOURCES given_grasps_test.cc
  LIBS scn_planning scn_baselines scn_world)
