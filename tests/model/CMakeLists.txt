# Model-format tests: the model file, metrics and the input grouping, no
# libtorch. test_util.cc (a small config, synthetic pairs and the test main)
# serves tests/training too.
scn_add_test(scn_model_format_test
  SOURCES model_file_test.cc metrics_test.cc inputs_test.cc plot_test.cc test_util.cc
  LIBS scn_model_format scn_world)
scn_add_test(scn_model_file_corrupt_test SOURCES model_file_corrupt_test.cc LIBS scn_model_format)
