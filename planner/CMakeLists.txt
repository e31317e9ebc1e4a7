# The episode report (report.json): scn_planner writes it, scn_bench_rearrange
# reads it.
add_library(scn_episode_report episode_report.cc)
target_link_libraries(scn_episode_report
  PUBLIC scn_planning absl::status absl::statusor
  PRIVATE scn_common absl::strings nlohmann_json::nlohmann_json scn_warnings)

# scn_planner: a thin process over core/perception and core/planning, wired
# to a robot driver and the collision service through client/.
add_library(scn_planner_episode observe.cc episode.cc frame_check.cc plan_age.cc
  driver_recovery.cc pictures.cc
  given_grasps.cc)
target_link_libraries(scn_planner_episode
  PUBLIC scn_episode_report scn_robot_driver_client scn_perception scn_planning absl::status
         absl::statusor
  PRIVATE scn_common absl::strings absl::str_format spdlog::spdlog scn_warnings)
# The planner's one config: flags, their SCN_ environment mirror, and the
# options they become.
add_library(scn_planner_config config.cc)
target_link_libraries(scn_planner_config
  PUBLIC scn_planner_episode scn_planning absl::status
  PRIVATE scn_world CLI11::CLI11 absl::strings scn_warnings)
add_executable(scn_planner main.cc)
target_link_libraries(scn_planner PRIVATE scn_planner_config scn_planner_episode scn_service_scorer
                      scn_client scn_robot_driver_client CLI11::CLI11 spdlog::spdlog
                      Threads::Threads scn_warnings)
# --record FILE.mcap: the episode as MCAP with Foxglove schemas (recorder.h),
# the scene clouds tapped on their way to the service (scene_tap.h).
add_library(scn_planner_recorder recorder.cc mcap_protobuf.cc scene_tap.cc)
target_link_libraries(scn_planner_recorder
  PUBLIC scn_planner_episode scn_record scn_robot_driver_client scn_planning absl::status
         absl::statusor
  PRIVATE scn_foxglove_proto scn_robot absl::strings spdlog::spdlog scn_warnings)
target_link_libraries(scn_planner PRIVATE scn_planner_recorder)
