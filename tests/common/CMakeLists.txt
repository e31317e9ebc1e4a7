scn_add_test(scn_common_test SOURCES progress_test.cc LIBS scn_common)
