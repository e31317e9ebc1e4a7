# Non-learned baselines behind the CollisionChecker interface: point fields,
# marching cubes, FCL on reconstructed or true meshes, field lookups, exact
# point distances. No libtorch.
add_library(scn_baselines
  common.cc
  point_field.cc
  marching_cubes.cc
  mesh_checker.cc
  sdf_checker.cc
  point_distance_checker.cc
)
target_link_libraries(scn_baselines
  PUBLIC scn_engine scn_world scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_warnings fcl Threads::Threads absl::str_format absl::strings)
