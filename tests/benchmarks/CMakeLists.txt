scn_add_test(scn_benchmarks_test
  SOURCES trajectory_benchmark_test.cc robot_benchmark_test.cc
  LIBS scn_benchmarks scn_world nlohmann_json::nlohmann_json)
