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
