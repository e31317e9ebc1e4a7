# scn_loadtest: the collision service's load generator (a benchmark process,
# bench/CMakeLists.txt): closed and open loops over unary calls or streams,
# latency percentiles, server memory sampled from /metrics.
add_executable(scn_loadtest main.cc)
target_link_libraries(scn_loadtest PRIVATE scn_client scn_robot scn_geometry scn_common scn_proto
                      gRPC::grpc++ CLI11::CLI11
                      nlohmann_json::nlohmann_json absl::status scn_warnings)
