scn_add_test(scn_common_test SOURCES progress_test.cc parallel_for_test.cc bounded_queue_test.cc LIBS scn_common)
scn_add_test(scn_common_file_io_test SOURCES file_io_test.cc LIBS scn_common)
scn_add_test(scn_common_byte_order_test SOURCES byte_order_test.cc LIBS scn_common)
scn_add_test(scn_common_stopwatch_test SOURCES stopwatch_test.cc LIBS scn_common)
