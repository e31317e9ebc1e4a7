# scn, the offline tool. Its bench-* subcommands are thin: flags into the
# options of a core/benchmarks entry point, its tables out (benchmark
# algorithms live in core/benchmarks, benchmark processes in bench/:
# bench/CMakeLists.txt). bench-mppi and bench-perception still hold their
# timing loops.
add_executable(scn main.cc world_flags.cc cmd_data.cc cmd_robot.cc cmd_bench_trajectory.cc
  cmd_bench_robot.cc cmd_bench_grasps.cc cmd_query_report.cc cmd_view.cc http_server.cc)
target_include_directories(scn PRIVATE ${PROJECT_SOURCE_DIR})
# scn view serves the bundled viewer (viewer/CMakeLists.txt).
target_compile_definitions(scn PRIVATE SCN_VIEWER_DIR="${SCN_VIEWER_DIR}")
add_dependencies(scn scn_viewer)
# world_flags.cc builds robot query objects (scn_planning) for the v2 pair mix.
target_link_libraries(scn PRIVATE scn_world scn_planning scn_robot CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json scn_warnings
                      scn_shipped_model)
# Module targets that exist are linked in below by their CMakeLists.
if(TARGET scn_robot)
  target_link_libraries(scn PRIVATE scn_robot)
endif()
# train, eval, model info and the engine benchmark (which times libtorch
# beside the engine) need libtorch; the rest of the tool does not.
if(TARGET scn_training)
  target_sources(scn PRIVATE cmd_model.cc cmd_engine.cc)
  target_link_libraries(scn PRIVATE scn_training scn_checkers_torch)
  target_compile_definitions(scn PRIVATE SCN_HAVE_TORCH=1)
endif()
target_link_libraries(scn PRIVATE scn_model_format scn_checkers)
if(TARGET scn_engine)
  target_link_libraries(scn PRIVATE scn_engine)
endif()
if(TARGET scn_benchmarks)
  target_link_libraries(scn PRIVATE scn_benchmarks)
endif()
if(TARGET scn_planning)
  target_sources(scn PRIVATE cmd_bench_mppi.cc)
  target_link_libraries(scn PRIVATE scn_planning)
endif()
# bench-mppi --target times the policy call through a running scn_server
# (client/ is configured after tools/; CMake resolves the name at generation).
if(SCN_BUILD_SERVICE)
  target_link_libraries(scn PRIVATE scn_service_scorer)
  target_compile_definitions(scn PRIVATE SCN_HAVE_SERVICE=1)
endif()
if(TARGET scn_perception)
  target_sources(scn PRIVATE cmd_bench_perception.cc)
  target_link_libraries(scn PRIVATE scn_perception)
endif()
