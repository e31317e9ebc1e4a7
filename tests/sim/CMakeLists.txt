# The simulated workcell's rules on hand-made scenes.
scn_add_test(scn_sim_test
  SOURCES
    grasp_test.cc
    motion_test.cc
    release_test.cc
    workcell_test.cc
  LIBS scn_sim scn_world scn_robot scn_geometry)

if(SCN_BUILD_SERVICE)
  # The driver process on loopback, through the client library.
  scn_add_test(scn_sim_driver_test
    SOURCES driver_service_test.cc
    LIBS scn_robot_driver_client scn_robot scn_geometry scn_common scn_proto gRPC::grpc++)
  target_compile_definitions(scn_sim_driver_test PRIVATE
    SCN_SIM_DRIVER_BIN="$<TARGET_FILE:scn_sim_driver>"
    SCN_PYTHON="${SCN_PYTHON3}"
    SCN_REFLECTION_CHECK="${PROJECT_SOURCE_DIR}/tests/service/reflection_check.py")
  add_dependencies(scn_sim_driver_test scn_sim_driver)
  # SIMULATION ONLY: the given-grasps protocol's grasps from the driver's
  # server in process, through the client.
  scn_add_test(scn_grasp_hints_test
    SOURCES grasp_hints_test.cc
    LIBS scn_sim_driver_lib scn_robot_driver_client scn_sim scn_geometry)
endif()
