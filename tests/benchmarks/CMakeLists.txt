scn_add_test(scn_benchmarks_test
  SOURCES trajectory_benchmark_test.cc grasp_benchmark_test.cc robot_benchmark_test.cc
  LIBS scn_benchmarks scn_world nlohmann_json::nlohmann_json)
# Ground-truth labels of the planner's recorded questions.
scn_add_test(scn_query_labels_test
  SOURCES query_labels_test.cc query_pairs_test.cc episode_labels_test.cc
  LIBS scn_benchmarks scn_planning scn_world scn_robot)
# The per-question report over labelled recordings.
scn_add_test(scn_query_report_test
  SOURCES query_report_test.cc query_rescore_test.cc
  LIBS scn_benchmarks scn_planning nlohmann_json::nlohmann_json)
