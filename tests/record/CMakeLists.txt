find_package(ZLIB REQUIRED)
scn_add_test(scn_record_mcap_writer_test SOURCES mcap_writer_test.cc
             LIBS scn_record scn_common PkgConfig::ZSTD ZLIB::ZLIB)
