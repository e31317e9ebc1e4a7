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

# The Python package (client/python/scn_client) with pytest, against real
# scn_server processes on loopback (tests/client/python/conftest.py).
if(TARGET scn_python_client)
  add_test(NAME scn_python_client_test
    COMMAND ${SCN_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scn_python_client_test PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${SCN_PYTHON_PKG_DIR}:${CMAKE_CURRENT_SOURCE_DIR}/python;SCN_SERVER_BIN=$<TARGET_FILE:scn_server>;MPLBACKEND=Agg")
endif()
