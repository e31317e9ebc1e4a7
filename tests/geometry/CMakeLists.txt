scn_add_test(scn_geometry_test SOURCES pose_test.cc mesh_io_test.cc mesh_properties_test.cc LIBS scn_geometry)
