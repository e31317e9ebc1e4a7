# Service tests: units (no network), the in-process service, and an
# end-to-end run of the real binaries on loopback.
scn_add_test(scn_service_unit_test
  SOURCES
    batcher_test.cc
    content_hash_test.cc
    encoding_cache_test.cc
    metrics_test.cc
    proto_codec_test.cc
  LIBS scn_service scn_client scn_engine scn_proto xxhash)

scn_add_test(scn_service_test
  SOURCES
    service_hardening_test.cc
    service_test.cc
  LIBS scn_service scn_client scn_proto scn_robot gRPC::grpc++)

# StreamQuery streams cancelled or dropped with requests in flight; forks
# a client process of itself to kill.
scn_add_test(scn_stream_cancel_test
  SOURCES stream_cancel_test.cc
  LIBS scn_service scn_client scn_proto gRPC::grpc++)

# Every cloud checker served by one server on the hand-made box scene.
scn_add_test(scn_served_checkers_test
  SOURCES served_checkers_test.cc ../baselines/test_scene.cc
  LIBS scn_service scn_client scn_checkers scn_robot scn_world)

scn_add_test(scn_service_e2e_test
  SOURCES e2e_test.cc
  LIBS scn_client scn_common scn_proto gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(scn_service_e2e_test PRIVATE
  SCN_SERVER_BIN="$<TARGET_FILE:scn_server>"
  SCN_CLIENT_BIN="$<TARGET_FILE:scn_client_cli>"
  SCN_LOADTEST_BIN="$<TARGET_FILE:scn_loadtest>"
  SCN_PYTHON="${SCN_PYTHON3}"
  SCN_PYTHON_GEN_DIR="${SCN_PYTHON_GEN_DIR}"
  SCN_PYTHON_EXAMPLE="${PROJECT_SOURCE_DIR}/client/python/scn_client_example.py"
  SCN_REFLECTION_CHECK="${CMAKE_CURRENT_SOURCE_DIR}/reflection_check.py")
add_dependencies(scn_service_e2e_test scn_server scn_client_cli scn_loadtest)
if(TARGET scn_python_stubs)
  add_dependencies(scn_service_e2e_test scn_python_stubs)
endif()

# scn_server, scn_client and scn_loadtest link no libtorch, with or without
# SCN_BUILD_TORCH (scn_server does when built with the libtorch checker).
if(NOT SCN_SERVER_LIBTORCH)
add_test(NAME ServingBinariesDoNotLinkLibtorch
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/no_libtorch_test.sh
          $<TARGET_FILE:scn_server> $<TARGET_FILE:scn_client_cli> $<TARGET_FILE:scn_loadtest>)
endif()
