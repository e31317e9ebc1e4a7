# The Foxglove message schemas (foxglove.*) as protobuf, written from the
# published definitions, for episode recordings (planner/recorder.h). A
# library of its own: editing a schema rebuilds neither the service's stubs
# nor anything that does not record. Imports resolve from the proto/ root
# (foxglove/Pose.proto) and protobuf's own well-known types.
file(GLOB _foxglove_protos CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_gen_srcs)
foreach(_proto ${_foxglove_protos})
  get_filename_component(_stem ${_proto} NAME_WE)
  list(APPEND _gen_srcs ${_gen_dir}/foxglove/${_stem}.pb.cc ${_gen_dir}/foxglove/${_stem}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${_gen_srcs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen_dir}
  COMMAND protobuf::protoc --proto_path=${SCN_PROTO_DIR} --cpp_out=${_gen_dir} ${_foxglove_protos}
  DEPENDS ${_foxglove_protos} protobuf::protoc
  COMMENT "protoc: foxglove schemas (C++)"
  VERBATIM)
add_library(scn_foxglove_proto ${_gen_srcs})
target_include_directories(scn_foxglove_proto SYSTEM PUBLIC ${_gen_dir})
target_link_libraries(scn_foxglove_proto PUBLIC protobuf::libprotobuf)
