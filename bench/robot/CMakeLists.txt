# scn_robot_bench: the robot model's per-configuration costs (kinematics,
# self-collision, the planner's table-plane test) on one thread; Google
# Benchmark.
find_package(benchmark REQUIRED)
add_executable(scn_robot_bench main.cc)
target_link_libraries(scn_robot_bench PRIVATE scn_robot scn_planning benchmark::benchmark)
