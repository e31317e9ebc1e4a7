# bench/: the benchmark processes. The rearrangement benchmark's tool over
# the three processes (tiny run), its result tables and chart, and its
# paired comparison.
scn_add_test(scn_bench_rearrange_test
  SOURCES bench_rearrange_test.cc paired_test.cc
  LIBS scn_rearrange_results scn_common scn_planning nlohmann_json::nlohmann_json)
target_compile_definitions(scn_bench_rearrange_test PRIVATE
  SCN_BENCH_REARRANGE_BIN="$<TARGET_FILE:scn_bench_rearrange>")
add_dependencies(scn_bench_rearrange_test scn_bench_rearrange)
