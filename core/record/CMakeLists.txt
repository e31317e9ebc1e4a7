# Episode recordings: the MCAP container (mcap_writer.h). No proto or gRPC:
# messages arrive serialized; the planner's recorder encodes them.
find_package(ZLIB REQUIRED)
add_library(scn_record mcap_writer.cc)
target_link_libraries(scn_record
  PUBLIC scn_common absl::status absl::statusor
  PRIVATE absl::strings PkgConfig::ZSTD ZLIB::ZLIB scn_warnings)
