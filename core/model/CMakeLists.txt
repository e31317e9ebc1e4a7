# The model file format below the engine, in plain C++ (the engine, the
# benchmarks and the fuzzers use it): the config, the model file, metrics and
# the scene and object input grouping. The libtorch network, trainer and
# evaluation are core/training.
add_library(scn_model_format
  model_config.cc
  model_file.cc
  metrics.cc
  inputs.cc
)
# zlib: the model file's CRC-32.
find_package(ZLIB REQUIRED)
target_link_libraries(scn_model_format
  PUBLIC scn_geometry scn_common
  PRIVATE ZLIB::ZLIB scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog)
