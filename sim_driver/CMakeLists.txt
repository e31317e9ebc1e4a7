# scn_sim_driver: the robot driver protocol over the simulated workcell.
# bench.cc is scn_sim_driver --bench, the driver timing its own control step
# on its own config: a mode of this binary, so it stays here rather than in
# bench/ (the benchmarks' rule: bench/CMakeLists.txt).
add_library(scn_sim_driver_lib
  convert.cc
  driver.cc
  faults.cc
  grasp_hints.cc
  bench.cc
)
target_link_libraries(scn_sim_driver_lib
  PUBLIC scn_sim absl::status absl::statusor
  PRIVATE scn_proto scn_robot gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog absl::strings
          Threads::Threads scn_warnings)
# SimGraspHints samples the given-grasps protocol's grasps (grasp_hints.cc).
target_link_libraries(scn_sim_driver_lib PRIVATE scn_planning)

add_executable(scn_sim_driver main.cc)
target_link_libraries(scn_sim_driver PRIVATE scn_sim_driver_lib spdlog::spdlog CLI11::CLI11 scn_warnings)
