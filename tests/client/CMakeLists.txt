# Tests of client/ (the collision service and robot driver clients, the
# planner's ServiceScorer), mirroring its sources.
scn_add_test(scn_client_unit_test
  SOURCES cloud_io_test.cc hash_ring_test.cc
  LIBS scn_client scn_engine)

# Against an in-process service (tests/service/loopback.h).
scn_add_test(scn_client_test
  SOURCES client_connection_test.cc service_scorer_test.cc
  LIBS scn_service_scorer scn_service scn_client scn_proto scn_checkers scn_baselines scn_planning
       scn_engine scn_robot gRPC::grpc++)
target_include_directories(scn_client_test PRIVATE ${PROJECT_SOURCE_DIR})
