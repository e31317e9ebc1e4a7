# Perception for the planner: depth image -> cloud in the robot base frame,
# robot removal by link geometry, workspace crop, RANSAC table plane,
# Euclidean clusters, target selection with normals. PCL is found here only
# (it adds configure time and VTK definitions); its types stay in the .cc
# files (table_plane.cc, clustering.cc, normals.cc). No file of this target
# is built with -march=native or -mavx2: Debian's PCL is built with 16-byte
# Eigen alignment and crashes when mixed with wider alignment.
find_package(PCL 1.13 REQUIRED COMPONENTS
  common search kdtree filters segmentation sample_consensus features)

add_library(scn_perception
  depth_to_cloud.cc
  robot_filter.cc
  workspace_crop.cc
  table_plane.cc
  clustering.cc
  normals.cc
  target.cc
  shape_completion.cc
  mirror_completion.cc
  cluster_merge.cc
  perceive.cc
  label_image.cc
  tabletop_frame.cc
  tsdf_fusion.cc
  fused_target.cc
)
target_link_libraries(scn_perception
  PUBLIC scn_world scn_robot scn_geometry scn_common absl::status absl::statusor
  PRIVATE scn_warnings ${PCL_LIBRARIES})
