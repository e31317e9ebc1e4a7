# The planner process end to end: the real scn_server, scn_sim_driver and
# scn_planner on loopback.
if(SCN_BUILD_SERVICE)
  scn_add_test(scn_planner_e2e_test
    SOURCES planner_e2e_test.cc
    LIBS scn_robot_driver_client scn_common nlohmann_json::nlohmann_json)
  target_compile_definitions(scn_planner_e2e_test PRIVATE
    SCN_SERVER_BIN="$<TARGET_FILE:scn_server>"
    SCN_SIM_DRIVER_BIN="$<TARGET_FILE:scn_sim_driver>"
    SCN_PLANNER_BIN="$<TARGET_FILE:scn_planner>")
  add_dependencies(scn_planner_e2e_test scn_server scn_sim_driver scn_planner)

  # The planner's fault handling (part of the fault suite): what it accepts
  # from a driver, its stale-plan rule, its driver recovery.
  scn_add_test(scn_planner_faults_unit_test
    SOURCES frame_check_test.cc plan_age_test.cc driver_recovery_test.cc
    LIBS scn_planner_episode
    LABELS faults)

  # The planner's config: flags, environment mirror, aliases, finalizing.
  scn_add_test(scn_planner_config_test
    SOURCES config_test.cc
    LIBS scn_planner_config scn_world CLI11::CLI11)

  # The planner's report.json: written and read through one type.
  scn_add_test(scn_episode_report_test
    SOURCES episode_report_test.cc
    LIBS scn_episode_report scn_common nlohmann_json::nlohmann_json)
endif()
