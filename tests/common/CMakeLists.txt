scn_add_test(scn_common_test SOURCES progress_test.cc parallel_for_test.cc bounded_queue_test.cc LIBS scn_common)
