# The checker catalogue: every checker by name and key=value parameters
# (learned engine and baselines). No gRPC, no libtorch.
add_library(scn_checkers
  catalogue.cc
  builtin_checkers.cc
)
target_link_libraries(scn_checkers
  PUBLIC scn_engine absl::status absl::statusor
  PRIVATE scn_baselines scn_model_format scn_common scn_warnings absl::strings
          absl::str_format)

# The libtorch learned checker as the catalogue's factory for devices other
# than the CPU engine (cuda, torch-cpu). Only processes that may link
# libtorch use it: the scn tool always, scn_server with SCN_LIBTORCH_CHECKER.
if(SCN_BUILD_TORCH)
  add_library(scn_checkers_torch torch_learned.cc)
  target_link_libraries(scn_checkers_torch
    PUBLIC scn_checkers
    PRIVATE scn_model scn_warnings)
endif()
