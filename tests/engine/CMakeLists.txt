# Engine tests. scn_engine_test needs no libtorch (the learned checker's
# robot adapter); learned_checker_test.cc compares the learned checker with
# core/model's libtorch CollisionNet and torch_checker_test.cc the libtorch
# device checker with the engine, so they are their own binary, built with
# SCN_BUILD_TORCH only.
scn_add_test(scn_engine_test
  SOURCES robot_checker_test.cc
  LIBS scn_engine scn_model_format scn_world scn_robot)
if(SCN_BUILD_TORCH)
  scn_add_test(scn_engine_torch_test
    SOURCES learned_checker_test.cc torch_checker_test.cc learned_test_util.cc
    LIBS scn_engine scn_model scn_checkers_torch scn_world scn_robot)
endif()
