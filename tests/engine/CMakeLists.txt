# Engine tests. scn_engine_test needs no libtorch (the learned checker's
# robot adapter); learned_checker_test.cc compares the learned checker with
# core/training's libtorch CollisionNet, so it is its own binary, built with
# SCN_BUILD_TORCH only.
scn_add_test(scn_engine_test
  SOURCES robot_checker_test.cc robot_trajectories_test.cc free_space_skip_test.cc
  LIBS scn_engine scn_model_format scn_world scn_robot scn_baselines)
if(SCN_BUILD_TORCH)
  scn_add_test(scn_engine_torch_test
    SOURCES learned_checker_test.cc learned_test_util.cc
    LIBS scn_engine scn_training scn_world scn_robot)
endif()
