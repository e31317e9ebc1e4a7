# The service contract. Generated C++ is compiled once, into scn_proto; the
# Python stubs for the example client are generated into the build tree by
# client/python from the same .proto files with the same protoc.
#   scn/collision/v1/collision_service.proto  the collision service
#   scn/health/v1/health.proto                the standard grpc.health.v1 protocol (client side)
#   scn/robot/v1/robot_driver.proto           the robot driver and the simulation control services
#   foxglove/*.proto                          Foxglove schemas of episode recordings (own target)
set(SCN_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "proto import root")
set(SCN_PROTO_STEMS scn/collision/v1/collision_service scn/health/v1/health
    scn/robot/v1/robot_driver
    CACHE INTERNAL "service .proto files, relative, without .proto")

set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR})
set(_gen_srcs)
set(_protos)
foreach(_stem ${SCN_PROTO_STEMS})
  list(APPEND _protos ${CMAKE_CURRENT_SOURCE_DIR}/${_stem}.proto)
  list(APPEND _gen_srcs
    ${_gen_dir}/${_stem}.pb.cc ${_gen_dir}/${_stem}.pb.h
    ${_gen_dir}/${_stem}.grpc.pb.cc ${_gen_dir}/${_stem}.grpc.pb.h)
endforeach()

add_custom_command(
  OUTPUT ${_gen_srcs}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --cpp_out=${_gen_dir}
    --grpc_out=${_gen_dir}
    --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
    ${_protos}
  DEPENDS ${_protos} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "protoc: scn.collision.v1 and grpc.health.v1 (C++)"
  VERBATIM)

add_library(scn_proto ${_gen_srcs})
# Generated code is not ours to warn about.
target_include_directories(scn_proto SYSTEM PUBLIC ${_gen_dir})
target_link_libraries(scn_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
add_subdirectory(foxglove)
