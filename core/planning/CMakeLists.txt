# Grasp planning on the Franka hand (the gripper as one body, antipodal
# grasp samplers) and the rearrangement planning algorithms (configuration
# scoring, grasp and placement selection, MPPI, the rearrangement policy).
# The grasp benchmark over them is in core/benchmarks.
add_library(scn_planning
  gripper.cc
  grasp_sampler.cc
  configuration_scorer.cc
  cloud_grasps.cc
  grasp_selection.cc
  given_grasps.cc
  placement.cc
  mppi.cc
  policy_transition.cc
  thresholds.cc
  rearrangement_policy.cc
  viewpoints.cc
  tcp_line.cc
  robot_query_objects.cc
  query_log.cc
  recording_scorer.cc
  timing_scorer.cc
  table_plane_scorer.cc
)
target_link_libraries(scn_planning
  PUBLIC scn_world scn_robot scn_geometry scn_common scn_engine absl::status absl::statusor
  PRIVATE scn_warnings absl::str_format spdlog::spdlog nlohmann_json::nlohmann_json
          Threads::Threads)
# zlib: the query log's CRC-32 (query_log.cc).
find_package(ZLIB REQUIRED)
target_link_libraries(scn_planning PRIVATE ZLIB::ZLIB absl::strings)
