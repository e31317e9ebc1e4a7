include(GoogleTest)

# scn_add_test(NAME SOURCES ... LIBS ... [LABELS ...]): one GoogleTest
# executable; its tests are discovered at test time and run from the source
# tree so they can reach tests/data and the shared assets next to the
# checkout. LABELS (e.g. faults: `ctest -L faults`) go on every test in it.
function(scn_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main scn_warnings
                        scn_shipped_model)
  target_compile_definitions(${name} PRIVATE
    SCN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SCN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  set(labels "")
  if(ARG_LABELS)
    set(labels LABELS "${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_MODE PRE_TEST
                       PROPERTIES TIMEOUT 600 ${labels})
endfunction()

add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(world)
add_subdirectory(robot)
add_subdirectory(planning)
add_subdirectory(baselines)
add_subdirectory(checkers)
add_subdirectory(benchmarks)
add_subdirectory(model)
add_subdirectory(training)
add_subdirectory(engine)
add_subdirectory(sim)
add_subdirectory(perception)
add_subdirectory(record)
add_subdirectory(tools)
if(SCN_BUILD_SERVICE)
  add_subdirectory(service)
  add_subdirectory(client)
  add_subdirectory(scaleout)
  add_subdirectory(planner)
  add_subdirectory(faults)
  add_subdirectory(bench)
endif()
