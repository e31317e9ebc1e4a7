# Model tests. net_test.cc and trainer_test.cc reach the libtorch modules
# directly (core/model/net_torch.h), so this binary links libtorch too.
scn_add_test(scn_model_test
  SOURCES model_file_test.cc calibrate_test.cc metrics_test.cc inputs_test.cc plot_test.cc net_test.cc
          trainer_test.cc test_util.cc
  LIBS scn_model torch ${TORCH_LIBRARIES})
