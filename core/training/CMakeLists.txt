# The learned model in libtorch, built with SCN_BUILD_TORCH (torch only in .cc
# files, so serving never links it): the network, the trainer, evaluation,
# calibration and the inputs of labelled pairs (core/world/pair.h).
if(SCN_BUILD_TORCH)
  add_library(scn_training
    pair_inputs.cc
    evaluate.cc
    calibrate.cc
    cpu_allocator.cc
    net.cc
    trainer.cc
  )
  target_link_libraries(scn_training
    PUBLIC scn_model_format scn_world scn_geometry scn_common
    PRIVATE torch ${TORCH_LIBRARIES} scn_warnings nlohmann_json::nlohmann_json spdlog::spdlog
            OpenMP::OpenMP_CXX)
endif()
