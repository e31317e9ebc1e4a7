# The checker catalogue: names, parameters, errors, and every checker on the
# hand-made table-and-box scene (tests/baselines/test_scene), including the
# one out-of-volume rule. No libtorch.
scn_add_test(scn_checkers_test
  SOURCES catalogue_test.cc volume_rule_test.cc ../baselines/test_scene.cc
  LIBS scn_checkers scn_baselines scn_world scn_geometry)

# The libtorch learned checker against the engine on libtorch's CPU (CUDA
# where present), with the engine tests' model helpers; built with
# SCN_BUILD_TORCH only.
if(SCN_BUILD_TORCH)
  scn_add_test(scn_checkers_torch_test
    SOURCES torch_checker_test.cc ../engine/learned_test_util.cc
    LIBS scn_checkers_torch scn_checkers scn_engine scn_world scn_robot)
endif()
