# scn_bench_rearrange: the rearrangement benchmark over the three processes
# (a benchmark process, bench/CMakeLists.txt). Its results (tables, JSON,
# chart, the paired comparison) read the planner's report
# (planner/episode_report.h), which core/benchmarks cannot depend on, so
# they stay beside the process.
add_library(scn_rearrange_results rearrange_results.cc paired.cc)
target_link_libraries(scn_rearrange_results
  PUBLIC scn_episode_report absl::status
  PRIVATE scn_common absl::strings absl::str_format nlohmann_json::nlohmann_json scn_warnings)
target_include_directories(scn_rearrange_results PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(scn_bench_rearrange main.cc)
target_link_libraries(scn_bench_rearrange PRIVATE scn_rearrange_results
                      scn_robot_driver_client scn_common scn_benchmarks scn_sim CLI11::CLI11
                      absl::strings
                      absl::str_format scn_warnings scn_shipped_model)
add_dependencies(scn_bench_rearrange scn_server scn_sim_driver scn_planner)
