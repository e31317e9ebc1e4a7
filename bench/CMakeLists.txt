# Benchmarks have two homes. The algorithms (library code, no gRPC: scenes,
# queries, metrics, tables) are in core/benchmarks (scn_benchmarks), and the
# scn tool's bench-* subcommands are thin flag parsers over them (the two
# that are not yet: tools/scn/CMakeLists.txt). The processes that run a
# benchmark against the project's binaries or the service are here, one
# folder each, under the binary names that scripts, docs and tests use:
#   rearrange/  scn_bench_rearrange: scn_server, scn_sim_driver and
#               scn_planner as processes, episodes scored by the simulator
#   engine/     scn_engine_bench: in-process engine throughput, the
#               reference for served throughput
#   load/       scn_loadtest: the service's load generator
#   robot/      scn_robot_bench: the robot model's per-configuration costs
#   fusion/     scn_bench_fusion: the wrist look's fused cloud against the
#               single external view (accuracy, coverage, time per view)
# A binary's own timing mode stays with it (scn_sim_driver --bench times the
# driver's control step on the driver's config).
add_subdirectory(rearrange)
add_subdirectory(engine)
add_subdirectory(load)
add_subdirectory(robot)
add_subdirectory(fusion)
