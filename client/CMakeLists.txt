# Clients of the collision service: the C++ library, the command-line
# client, the load tester and the Python example (stubs generated here, at
# build time, from proto/ with the system protoc and grpc_python_plugin).
add_library(scn_client
  collision_client.cc
  collision_service.cc
  cloud_io.cc
  hash_ring.cc
  replicated_client.cc
  synthetic.cc
)
target_link_libraries(scn_client
  PUBLIC scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_proto gRPC::grpc++ nlohmann_json::nlohmann_json absl::strings
          spdlog::spdlog scn_warnings)

# The robot driver's clients (scn.robot.v1): RobotDriver, for planners, and
# the simulator's SimControl, for evaluation harnesses.
add_library(scn_robot_driver_client robot_driver_client.cc robot_proto.cc sim_control_client.cc)
target_link_libraries(scn_robot_driver_client
  PUBLIC scn_world scn_robot scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_proto gRPC::grpc++ absl::strings scn_warnings)

# core/planning's ConfigurationScorer over the collision service.
add_library(scn_service_scorer service_scorer.cc)
target_link_libraries(scn_service_scorer
  PUBLIC scn_client scn_planning absl::status absl::statusor
  PRIVATE absl::strings scn_warnings)
add_executable(scn_robot_client robot_driver_cli.cc)
target_link_libraries(scn_robot_client PRIVATE scn_robot_driver_client CLI11::CLI11 scn_warnings)

add_executable(scn_client_cli main.cc)
set_target_properties(scn_client_cli PROPERTIES OUTPUT_NAME scn_client)
target_link_libraries(scn_client_cli PRIVATE scn_client scn_geometry CLI11::CLI11
                      nlohmann_json::nlohmann_json scn_warnings)


# Python stubs: <build>/client/python/gen/{scn/collision/v1,grpc/health/v1}/*_pb2*.py
# Debian's python3-grpcio lives in the system interpreter; prefer it over
# any other python3 on PATH.
find_program(SCN_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SCN_PYTHON3)
  find_program(SCN_PYTHON3 NAMES python3)
endif()
find_program(SCN_GRPC_PYTHON_PLUGIN NAMES grpc_python_plugin)
set(SCN_PYTHON_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/python/gen CACHE INTERNAL "python stubs")
if(SCN_GRPC_PYTHON_PLUGIN)
  set(_py_out)
  set(_protos)
  foreach(_stem ${SCN_PROTO_STEMS})
    list(APPEND _protos ${SCN_PROTO_DIR}/${_stem}.proto)
    list(APPEND _py_out ${SCN_PYTHON_GEN_DIR}/${_stem}_pb2.py ${SCN_PYTHON_GEN_DIR}/${_stem}_pb2_grpc.py)
  endforeach()
  add_custom_command(
    OUTPUT ${_py_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SCN_PYTHON_GEN_DIR}
    COMMAND protobuf::protoc
      --proto_path=${SCN_PROTO_DIR}
      --python_out=${SCN_PYTHON_GEN_DIR}
      --grpc_python_out=${SCN_PYTHON_GEN_DIR}
      --plugin=protoc-gen-grpc_python=${SCN_GRPC_PYTHON_PLUGIN}
      ${_protos}
    DEPENDS ${_protos} protobuf::protoc
    COMMENT "protoc: Python stubs for the example client"
    VERBATIM)
  add_custom_target(scn_python_stubs ALL DEPENDS ${_py_out})
else()
  message(STATUS "grpc_python_plugin not found: no Python stubs (install protobuf-compiler-grpc)")
endif()

# The Python package scn_client: its sources copied next to stubs generated
# from proto/ (gen_stubs.py, the generator pip's build runs too), so that
# PYTHONPATH=<build>/client/python/pkg imports it from the build tree.
set(SCN_PYTHON_PKG_DIR ${CMAKE_CURRENT_BINARY_DIR}/python/pkg CACHE INTERNAL "scn_client package")
if(SCN_GRPC_PYTHON_PLUGIN)
  set(_pkg_sources __init__.py arrays.py channel.py client.py convert.py errors.py pipeline.py
      types.py wire.py py.typed)
  set(_pkg_in)
  set(_pkg_out)
  foreach(_f ${_pkg_sources})
    list(APPEND _pkg_in ${CMAKE_CURRENT_SOURCE_DIR}/python/scn_client/${_f})
    list(APPEND _pkg_out ${SCN_PYTHON_PKG_DIR}/scn_client/${_f})
  endforeach()
  set(_pkg_protos)
  foreach(_stem scn/collision/v1/collision_service scn/health/v1/health)
    list(APPEND _pkg_protos ${SCN_PROTO_DIR}/${_stem}.proto)
  endforeach()
  set(_pkg_stamp ${SCN_PYTHON_PKG_DIR}/stubs.stamp)
  add_custom_command(
    OUTPUT ${_pkg_stamp}
    COMMAND ${SCN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/gen_stubs.py
      --proto-dir ${SCN_PROTO_DIR} --out ${SCN_PYTHON_PKG_DIR}/scn_client/_proto
      --protoc $<TARGET_FILE:protobuf::protoc> --plugin ${SCN_GRPC_PYTHON_PLUGIN}
      --stamp ${_pkg_stamp}
    DEPENDS ${_pkg_protos} ${CMAKE_CURRENT_SOURCE_DIR}/python/gen_stubs.py protobuf::protoc
    COMMENT "protoc: Python stubs for the scn_client package"
    VERBATIM)
  add_custom_command(
    OUTPUT ${_pkg_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SCN_PYTHON_PKG_DIR}/scn_client
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_pkg_in} ${SCN_PYTHON_PKG_DIR}/scn_client/
    DEPENDS ${_pkg_in}
    COMMENT "scn_client: Python package sources into the build tree"
    VERBATIM)
  add_custom_target(scn_python_client ALL DEPENDS ${_pkg_stamp} ${_pkg_out})
endif()
