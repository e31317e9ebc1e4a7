add_library(scn_geometry
  pose.cc
  pose_rows.cc
  polygon2d.cc
  mesh_io.cc
  internal/mesh_formats.cc
  internal/obj_io.cc
  internal/stl_io.cc
  internal/ply_io.cc
  mesh_properties.cc
  distance_bound_grid.cc
)
target_include_directories(scn_geometry PRIVATE ${QHULL_INCLUDE_DIR})
target_link_libraries(scn_geometry
  PUBLIC scn_common Eigen3::Eigen
  PRIVATE scn_warnings absl::str_format ${QHULL_R_LIB})
