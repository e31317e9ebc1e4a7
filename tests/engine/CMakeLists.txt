# Engine tests (built with the model: the learned checker is compared with
# core/model's libtorch CollisionNet, so this binary links libtorch).
scn_add_test(scn_engine_test
  SOURCES learned_checker_test.cc thread_pool_test.cc robot_checker_test.cc
  LIBS scn_engine scn_model scn_world scn_robot)
