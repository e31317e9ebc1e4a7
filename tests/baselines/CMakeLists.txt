# Baseline checkers (no libtorch): fields, marching cubes, the mesh, field and
# point-distance checkers.
scn_add_test(scn_baselines_test
  SOURCES point_field_test.cc marching_cubes_test.cc mesh_checker_test.cc sdf_checker_test.cc
          point_distance_checker_test.cc
          test_scene.cc
  LIBS scn_baselines scn_world scn_geometry)
