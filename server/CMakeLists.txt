# The collision service: scn_service (everything but main) and scn_server.
add_library(scn_service
  batcher.cc
  checker_params.cc
  config.cc
  content_hash.cc
  encoding_cache.cc
  http_server.cc
  metrics.cc
  query_executor.cc
  service.cc
  task_pool.cc
)
target_link_libraries(scn_service
  PUBLIC scn_checkers scn_engine scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_proto scn_robot gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog
          CLI11::CLI11 absl::strings absl::str_format Threads::Threads scn_warnings)
target_compile_definitions(scn_service PRIVATE SCN_VERSION="${PROJECT_VERSION}")

add_executable(scn_server main.cc)
target_link_libraries(scn_server PRIVATE scn_service spdlog::spdlog CLI11::CLI11 scn_warnings)

# In-process engine throughput, the reference for served throughput.
add_executable(scn_engine_bench bench_engine.cc)
target_link_libraries(scn_engine_bench PRIVATE scn_service scn_client CLI11::CLI11 scn_warnings)
