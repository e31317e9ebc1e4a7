# The benchmarks' algorithms: library code, no gRPC (the processes that run
# benchmarks against the binaries are in bench/, the scn tool's bench-*
# subcommands are thin flag parsers over this; bench/CMakeLists.txt). The
# paper's benchmarks over every checker, side by side: the trajectory
# benchmark (Table I), the grasp benchmark (Table II: antipodal grasps of
# core/planning labelled by FCL) and the robot benchmark (Panda
# configurations through RobotCollisionChecker). Checkers come from the
# catalogue; metrics from the (torch-free) model format target.
add_library(scn_benchmarks
  trajectory_benchmark.cc
  grasp_benchmark.cc
  methods.cc
  robot_configs.cc
  robot_benchmark.cc
  robot_report.cc
  query_labels.cc
  query_pairs.cc
  query_report.cc
  query_rescore.cc
  policy_call_benchmark.cc
)
target_link_libraries(scn_benchmarks
  PUBLIC scn_baselines scn_checkers scn_planning scn_engine scn_world scn_robot scn_geometry
         scn_common scn_model_format absl::status absl::statusor
  PRIVATE scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog
          absl::str_format absl::strings)
