find_package(ZLIB REQUIRED)
scn_add_test(scn_record_mcap_writer_test SOURCES mcap_writer_test.cc
             LIBS scn_record scn_common PkgConfig::ZSTD ZLIB::ZLIB)

# A recorded episode and its independent readers. The planner's recording
# test leaves its file at SCN_RECORDED_EPISODE (fixture
# scn_recorded_episode); the Node reader (@mcap/core, pinned by
# viewer/package-lock.json, installed by scripts/install_deps.sh) then
# checks every record, CRC and schema of that same file.
if(SCN_BUILD_SERVICE)
  # The scorer tap behind /service/scene forwards every call.
  scn_add_test(scn_scene_tap_test SOURCES scene_tap_test.cc LIBS scn_planner_recorder)
  # The recorder alone: contacts, deletions, no /sim/ without ground truth.
  scn_add_test(scn_recorder_test SOURCES recorder_test.cc
               LIBS scn_planner_recorder scn_foxglove_proto scn_robot scn_common PkgConfig::ZSTD
                    ZLIB::ZLIB)
  # Protobuf on MCAP: descriptor sets with their imports, bytes from pieces.
  scn_add_test(scn_mcap_protobuf_test SOURCES mcap_protobuf_test.cc
               LIBS scn_planner_recorder scn_foxglove_proto scn_common PkgConfig::ZSTD ZLIB::ZLIB)

  set(SCN_RECORDED_EPISODE ${CMAKE_CURRENT_BINARY_DIR}/recorded_episode.mcap)
  add_executable(scn_episode_recording_test episode_recording_test.cc)
  target_link_libraries(scn_episode_recording_test PRIVATE scn_common scn_foxglove_proto
                        PkgConfig::ZSTD ZLIB::ZLIB GTest::gtest GTest::gtest_main scn_warnings)
  target_compile_definitions(scn_episode_recording_test PRIVATE
    SCN_SERVER_BIN="$<TARGET_FILE:scn_server>"
    SCN_SIM_DRIVER_BIN="$<TARGET_FILE:scn_sim_driver>"
    SCN_PLANNER_BIN="$<TARGET_FILE:scn_planner>"
    SCN_RECORDED_EPISODE="${SCN_RECORDED_EPISODE}")
  add_dependencies(scn_episode_recording_test scn_server scn_sim_driver scn_planner)
  gtest_discover_tests(scn_episode_recording_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_MODE PRE_TEST
                       PROPERTIES TIMEOUT 600 FIXTURES_SETUP scn_recorded_episode)

  # Without node the test still runs, and fails saying so.
  find_program(SCN_NODE node)
  set(_topics /tf /robot/links /camera/depth /perception/scene /perception/target /service/scene
      /planner/mppi /planner/grasps /planner/log /sim/objects)
  set(_expect)
  foreach(_t ${_topics})
    list(APPEND _expect --expect-topic ${_t})
  endforeach()
  if(SCN_NODE)
    add_test(NAME scn_record_node_reader
             COMMAND ${SCN_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/read_with_mcap_core.cjs
                     ${SCN_RECORDED_EPISODE} ${_expect})
  else()
    message(WARNING "node not found (scripts/install_deps.sh): scn_record_node_reader will fail")
    add_test(NAME scn_record_node_reader COMMAND sh -c "echo node not found; exit 1")
  endif()
  set_tests_properties(scn_record_node_reader PROPERTIES
    FIXTURES_REQUIRED scn_recorded_episode TIMEOUT 120)
endif()

# The viewer in headless Chromium (Debian chromium, software WebGL) on the
# same recording, through `scn view` on loopback: the cloud and the robot
# drawn, the timeline moving the robot (tests/record/viewer_browser_test.py).
if(SCN_BUILD_SERVICE)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME scn_viewer_browser
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_browser_test.py
                   $<TARGET_FILE:scn> ${SCN_RECORDED_EPISODE} ${CMAKE_CURRENT_BINARY_DIR}/viewer)
  set_tests_properties(scn_viewer_browser PROPERTIES
    FIXTURES_REQUIRED scn_recorded_episode TIMEOUT 300)
endif()
