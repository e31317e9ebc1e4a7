# scn_engine_bench: in-process engine throughput, the reference for served
# throughput (a benchmark process, bench/CMakeLists.txt); checkers are
# resolved as scn_server resolves them.
add_executable(scn_engine_bench main.cc)
target_link_libraries(scn_engine_bench PRIVATE scn_service scn_client CLI11::CLI11 scn_warnings)
