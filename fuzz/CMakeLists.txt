# libFuzzer targets for every parser of outside input, and the seed-corpus
# generator. Configured only with -DSCN_BUILD_FUZZ=ON and clang
# (CC=clang CXX=clang++); the build then holds these targets and the project
# libraries they link, nothing else. scripts/fuzz.sh drives it; see
# docs/reliability.md.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SCN_BUILD_FUZZ needs clang: configure with CC=clang CXX=clang++")
endif()

# Everything in this build is instrumented for coverage (fuzzer-no-link),
# AddressSanitizer and UBSan; UB aborts so that libFuzzer records the input.
# -O1 with asserts on (no NDEBUG): Eigen's range checks run too.
set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g")
set(CMAKE_C_FLAGS_RELEASE "-O1 -g")
set(SCN_FUZZ_SANITIZERS address,undefined)
add_compile_options(-fsanitize=fuzzer-no-link,${SCN_FUZZ_SANITIZERS} -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=${SCN_FUZZ_SANITIZERS})

# The core modules the readers live in, built only as far as a target needs
# them; libtorch is never involved.
set(SCN_BUILD_TORCH OFF)
add_subdirectory(${PROJECT_SOURCE_DIR}/core ${CMAKE_BINARY_DIR}/core EXCLUDE_FROM_ALL)

# The client's cloud and pose readers live in scn_client, which links gRPC:
# they are compiled here from their own source. The model file reader is the
# torch-free scn_model_format.
add_library(scn_fuzz_client_io STATIC ${PROJECT_SOURCE_DIR}/client/cloud_io.cc)
target_link_libraries(scn_fuzz_client_io
  PUBLIC scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_engine nlohmann_json::nlohmann_json absl::strings)

# The service's request decoding (server/proto_codec.cc) with the generated
# protobuf code; gRPC's and protobuf's own libraries come uninstrumented
# from Debian, so coverage and sanitizers reach the codec, not protobuf.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
add_subdirectory(${PROJECT_SOURCE_DIR}/proto ${CMAKE_BINARY_DIR}/proto EXCLUDE_FROM_ALL)
add_library(scn_fuzz_proto_codec STATIC ${PROJECT_SOURCE_DIR}/server/proto_codec.cc)
target_include_directories(scn_fuzz_proto_codec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(scn_fuzz_proto_codec
  PUBLIC scn_proto scn_engine scn_robot scn_geometry scn_common absl::status absl::statusor
  PRIVATE absl::strings absl::str_format)

set(SCN_FUZZ_TARGETS "" CACHE INTERNAL "libFuzzer targets")
# scn_add_fuzzer(NAME SOURCE src LIBS ... [DEFINES ...])
function(scn_add_fuzzer name)
  cmake_parse_arguments(ARG "" "SOURCE" "LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${ARG_SOURCE})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} scn_warnings)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set(SCN_FUZZ_TARGETS ${SCN_FUZZ_TARGETS} ${name} CACHE INTERNAL "libFuzzer targets")
endfunction()

scn_add_fuzzer(fuzz_obj SOURCE fuzz_mesh.cc LIBS scn_geometry DEFINES SCN_FUZZ_MESH_FORMAT=0)
scn_add_fuzzer(fuzz_stl SOURCE fuzz_mesh.cc LIBS scn_geometry DEFINES SCN_FUZZ_MESH_FORMAT=1)
scn_add_fuzzer(fuzz_ply_mesh SOURCE fuzz_mesh.cc LIBS scn_geometry DEFINES SCN_FUZZ_MESH_FORMAT=2)
scn_add_fuzzer(fuzz_ply_cloud SOURCE fuzz_cloud.cc LIBS scn_fuzz_client_io scn_engine
               DEFINES SCN_FUZZ_CLOUD_FORMAT=0)
scn_add_fuzzer(fuzz_pcd_cloud SOURCE fuzz_cloud.cc LIBS scn_fuzz_client_io scn_engine
               DEFINES SCN_FUZZ_CLOUD_FORMAT=1)
scn_add_fuzzer(fuzz_pose_rows SOURCE fuzz_pose_rows.cc LIBS scn_fuzz_client_io scn_engine)
scn_add_fuzzer(fuzz_validate SOURCE fuzz_validate.cc LIBS scn_engine)
scn_add_fuzzer(fuzz_proto_codec SOURCE fuzz_proto_codec.cc LIBS scn_fuzz_proto_codec)
scn_add_fuzzer(fuzz_model_file SOURCE fuzz_model_file.cc LIBS scn_model_format)
scn_add_fuzzer(fuzz_shard SOURCE fuzz_shard.cc LIBS scn_world)
scn_add_fuzzer(fuzz_pair_record SOURCE fuzz_pair_record.cc LIBS scn_world)

# Writes the seed corpus (fuzz/corpus/<target>/) with the project's own
# writers; run by scripts/fuzz.sh --seed. An ordinary program, not a fuzzer.
add_executable(fuzz_make_seeds make_seeds.cc)
target_link_libraries(fuzz_make_seeds PRIVATE scn_model_format scn_world scn_geometry scn_proto scn_warnings)
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

# One file that names the targets, for scripts/fuzz.sh.
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/fuzz/targets.txt CONTENT "$<JOIN:${SCN_FUZZ_TARGETS},\n>\n")
