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

# The libtorch learned checker (torch_checker.cc, on the engine's inputs with
# core/training's network) and its catalogue factory for devices other than
# the CPU engine (cuda, torch-cpu). Only processes that may link libtorch use
# it: the scn tool always, scn_server with SCN_LIBTORCH_CHECKER. OpenMP as in
# scn_training: torch_checker.cc reads libtorch's headers as net.cc does.
if(SCN_BUILD_TORCH)
  add_library(scn_checkers_torch torch_learned.cc torch_checker.cc)
  target_link_libraries(scn_checkers_torch
    PUBLIC scn_checkers
    PRIVATE scn_training torch ${TORCH_LIBRARIES} scn_warnings OpenMP::OpenMP_CXX)
endif()
