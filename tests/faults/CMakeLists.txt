# The fault-injection suite (`ctest -L faults`, docs/reliability.md): the
# real scn_server, scn_sim_driver and scn_planner on loopback under bad
# driver data, a dying or hung planner, a restarting driver, a slow or
# stalled link (scn_fault_proxy) and a replica killed mid-episode. Every test
# here carries the label.
add_executable(scn_fault_proxy fault_proxy.cc)
target_link_libraries(scn_fault_proxy PRIVATE CLI11::CLI11 Threads::Threads scn_warnings)

scn_add_test(scn_faults_test
  SOURCES driver_faults_test.cc link_faults_test.cc service_faults_test.cc
  LIBS scn_robot_driver_client scn_common nlohmann_json::nlohmann_json
  LABELS faults)
target_include_directories(scn_faults_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(scn_faults_test PRIVATE
  SCN_SERVER_BIN="$<TARGET_FILE:scn_server>"
  SCN_SIM_DRIVER_BIN="$<TARGET_FILE:scn_sim_driver>"
  SCN_PLANNER_BIN="$<TARGET_FILE:scn_planner>"
  SCN_FAULT_PROXY_BIN="$<TARGET_FILE:scn_fault_proxy>"
  # The balancer (tests/scaleout/replicas.h): nginx and its config renderer.
  SCN_NGINX_BIN="${SCN_NGINX}"
  SCN_NGINX_RENDER="${PROJECT_SOURCE_DIR}/deploy/nginx/render_conf.py"
  SCN_PYTHON="${SCN_PYTHON3}")
add_dependencies(scn_faults_test scn_server scn_sim_driver scn_planner scn_fault_proxy)
