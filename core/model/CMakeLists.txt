# The learned model: torch-free model file / config / metrics / input code,
# and the libtorch network, trainer and evaluation (torch only in .cc files).
add_library(scn_model
  model_config.cc
  model_file.cc
  metrics.cc
  inputs.cc
  evaluate.cc
  calibrate.cc
  synthetic.cc
  openmp_env.cc
  cpu_allocator.cc
  net.cc
  trainer.cc
)
# zlib: the model file's CRC-32.
find_package(ZLIB REQUIRED)
target_link_libraries(scn_model
  PUBLIC scn_world scn_geometry scn_common
  PRIVATE ZLIB::ZLIB torch ${TORCH_LIBRARIES} scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog
          OpenMP::OpenMP_CXX)
