scn_add_test(scn_world_shapes_test SOURCES shapes_test.cc LIBS scn_world)
scn_add_test(scn_world_render_test SOURCES camera_test.cc renderer_test.cc LIBS scn_world)
scn_add_test(scn_world_data_test SOURCES collision_test.cc scene_test.cc dataset_test.cc LIBS scn_world)
scn_add_test(scn_world_dataset_corrupt_test SOURCES dataset_corrupt_test.cc LIBS scn_world)
