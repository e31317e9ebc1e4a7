# Model tests. The model-file format, metrics and input grouping need no
# libtorch (scn_model_format_test); net_test.cc and trainer_test.cc reach the
# libtorch modules directly (core/model/net_torch.h), so scn_model_test links
# libtorch and is built with SCN_BUILD_TORCH only.
scn_add_test(scn_model_format_test
  SOURCES model_file_test.cc metrics_test.cc inputs_test.cc plot_test.cc test_util.cc
  LIBS scn_model_format)
if(SCN_BUILD_TORCH)
  scn_add_test(scn_model_test
    SOURCES net_test.cc trainer_test.cc test_util.cc
    LIBS scn_model torch ${TORCH_LIBRARIES})
endif()
scn_add_test(scn_model_file_corrupt_test SOURCES model_file_corrupt_test.cc LIBS scn_model_format)
