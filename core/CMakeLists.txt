# The core library: no gRPC, no proto. One target per module.
add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(world)
add_subdirectory(robot)
add_subdirectory(engine)
if(SCN_BUILD_TORCH)
  add_subdirectory(model)
endif()
