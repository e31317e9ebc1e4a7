# Training tests: the libtorch network, trainer, calibration and the inputs of
# labelled pairs. net_test.cc and trainer_test.cc reach the libtorch modules
# directly (core/training/net_torch.h), so scn_training_test links libtorch and
# is built with SCN_BUILD_TORCH only.
if(SCN_BUILD_TORCH)
  scn_add_test(scn_training_test
    SOURCES net_test.cc trainer_test.cc calibrate_test.cc pair_inputs_test.cc ../model/test_util.cc
    LIBS scn_training torch ${TORCH_LIBRARIES})
endif()
