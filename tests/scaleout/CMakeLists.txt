# Scale-out: the client's hash ring, and three real scn_server replicas on
# loopback behind nginx (deploy/nginx; skipped when nginx is absent) and
# behind the client's own ring, also with the planner's scorer over it.
find_program(SCN_NGINX NAMES nginx PATHS /usr/sbin /usr/local/sbin)
if(NOT SCN_NGINX)
  set(SCN_NGINX /usr/sbin/nginx)
endif()

scn_add_test(scn_scaleout_test
  SOURCES scaleout_test.cc scorer_ring_test.cc
  LIBS scn_client scn_service_scorer scn_geometry absl::status)
target_compile_definitions(scn_scaleout_test PRIVATE
  SCN_SERVER_BIN="$<TARGET_FILE:scn_server>"
  SCN_NGINX_BIN="${SCN_NGINX}"
  SCN_NGINX_RENDER="${PROJECT_SOURCE_DIR}/deploy/nginx/render_conf.py"
  SCN_PYTHON="${SCN_PYTHON3}")
target_include_directories(scn_scaleout_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(scn_scaleout_test scn_server)

# deploy/k8s (and the compose scale-out) against the server's flags and the
# balancer template.
add_test(NAME scn_k8s_manifests_check
  COMMAND ${SCN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/k8s_check.py
    --k8s ${PROJECT_SOURCE_DIR}/deploy/k8s
    --server-bin $<TARGET_FILE:scn_server>
    --render ${PROJECT_SOURCE_DIR}/deploy/nginx/render_conf.py
    --nginx ${SCN_NGINX}
    --compose ${PROJECT_SOURCE_DIR}/deploy/docker-compose.scaleout.yml)
set_tests_properties(scn_k8s_manifests_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# deploy/docker-compose.yml (collision service, simulated driver, planner)
# against the binaries' flags, variables and ports; then the same commands
# on loopback for one tiny episode (the planner end-to-end test's scene:
# seed 4, one object, planner seed 1).
set(SCN_COMPOSE_CHECK ${SCN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/compose_check.py
  --compose ${PROJECT_SOURCE_DIR}/deploy/docker-compose.yml
  --override ${PROJECT_SOURCE_DIR}/deploy/docker-compose.sim.yml
  --dockerfile ${PROJECT_SOURCE_DIR}/Dockerfile
  --build-dir ${PROJECT_BINARY_DIR}
  --binary $<TARGET_FILE:scn_server> --binary $<TARGET_FILE:scn_sim_driver>
  --binary $<TARGET_FILE:scn_planner> --binary $<TARGET_FILE:scn_client_cli>
  --binary $<TARGET_FILE:scn_robot_client>)
add_test(NAME scn_compose_check COMMAND ${SCN_COMPOSE_CHECK})
add_test(NAME scn_compose_loopback COMMAND ${SCN_COMPOSE_CHECK}
  --loopback ${CMAKE_CURRENT_BINARY_DIR}/compose_loopback
  --set SCN_SIM_SEED=4 --set SCN_SIM_OBJECTS=1 --set SCN_SIM_REAL_TIME_FACTOR=0
  --set SCN_PLANNER_TARGETS=1 --set SCN_PLANNER_SEED=1 --set SCN_PLANNER_ROLLOUTS=40
  --set SCN_PLANNER_HORIZON=20 --set SCN_PLANNER_CHECKS_PER_SEGMENT=3
  --set SCN_PLANNER_TIME_LIMIT_S=120 --min-moved 1)
set_tests_properties(scn_compose_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
set_tests_properties(scn_compose_loopback PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
