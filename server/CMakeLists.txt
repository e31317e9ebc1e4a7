# The collision service: scn_service (everything but main) and scn_server.
find_package(prometheus-cpp CONFIG REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_library(scn_service
  batcher.cc
  checker_params.cc
  config.cc
  content_hash.cc
  encoding_cache.cc
  encoding_store.cc
  metrics.cc
  metrics_http.cc
  proto_codec.cc
  query_executor.cc
  service.cc
  service_core.cc
  stream_query_reactor.cc
  task_pool.cc
  unary_reactors.cc
  upload_stream_reactor.cc
)
target_link_libraries(scn_service
  PUBLIC scn_checkers scn_engine scn_geometry scn_common absl::status absl::statusor prometheus-cpp::core
  PRIVATE scn_proto scn_robot gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog
          CLI11::CLI11 absl::strings absl::str_format Threads::Threads
          PkgConfig::XXHASH scn_warnings)
target_compile_definitions(scn_service PRIVATE SCN_VERSION="${PROJECT_VERSION}")

add_executable(scn_server main.cc)
target_link_libraries(scn_server PRIVATE scn_service spdlog::spdlog CLI11::CLI11 scn_warnings)
if(SCN_SERVER_LIBTORCH)
  target_link_libraries(scn_server PRIVATE scn_checkers_torch)
  target_compile_definitions(scn_server PRIVATE SCN_HAVE_TORCH_CHECKER=1)
endif()
