# The learned model in two targets, so that serving never links libtorch:
# scn_model_format: the model-file format, config, metrics, input grouping
#   and synthetic pairs (plain C++; the engine and the benchmarks use it);
# scn_model: the libtorch network, trainer, evaluation and the learned
#   checker on a libtorch device (torch only in .cc files), built with
#   SCN_BUILD_TORCH.
add_library(scn_model_format
  model_config.cc
  model_file.cc
  metrics.cc
  inputs.cc
  synthetic.cc
  openmp_env.cc
)
# zlib: the model file's CRC-32.
find_package(ZLIB REQUIRED)
target_link_libraries(scn_model_format
  PUBLIC scn_world scn_geometry scn_common
  PRIVATE ZLIB::ZLIB scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog)

if(SCN_BUILD_TORCH)
  add_library(scn_model
    evaluate.cc
    calibrate.cc
    cpu_allocator.cc
    net.cc
    torch_checker.cc
    trainer.cc
  )
  target_link_libraries(scn_model
    PUBLIC scn_model_format scn_world scn_geometry scn_common
           scn_engine  # torch_checker.h: a CollisionChecker on the engine's inputs
    PRIVATE torch ${TORCH_LIBRARIES} scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog
            OpenMP::OpenMP_CXX)
endif()
