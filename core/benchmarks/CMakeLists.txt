# The paper's benchmarks over every checker, side by side: the trajectory
# benchmark (Table I) and the robot benchmark (Panda configurations through
# RobotCollisionChecker). Checkers come from the catalogue; metrics from the
# (torch-free) model format target.
add_library(scn_benchmarks
  trajectory_benchmark.cc
  methods.cc
  robot_configs.cc
  robot_benchmark.cc
  robot_report.cc
  query_labels.cc
)
target_link_libraries(scn_benchmarks
  PUBLIC scn_baselines scn_checkers scn_engine scn_world scn_robot scn_geometry scn_common
         absl::status absl::statusor
  PRIVATE scn_planning scn_model_format scn_warnings nlohmann_json::nlohmann_json
          absl::str_format absl::strings)
