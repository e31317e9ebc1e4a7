# The checker catalogue: names, parameters, errors, and every checker on the
# hand-made table-and-box scene (tests/baselines/test_scene), including the
# one out-of-volume rule. No libtorch.
scn_add_test(scn_checkers_test
  SOURCES catalogue_test.cc volume_rule_test.cc ../baselines/test_scene.cc
  LIBS scn_checkers scn_baselines scn_world scn_geometry)
