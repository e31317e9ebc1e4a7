# The core library: no gRPC, no proto. One target per module. Everything
# builds without libtorch except scn_model (network, trainer, evaluation).
add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(world)
add_subdirectory(robot)
add_subdirectory(model)
add_subdirectory(engine)
add_subdirectory(planning)
add_subdirectory(baselines)
add_subdirectory(checkers)
add_subdirectory(benchmarks)
add_subdirectory(sim)
add_subdirectory(perception)
