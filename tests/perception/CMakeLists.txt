# Perception stages on depth frames rendered by core/world's renderer.
scn_add_test(scn_perception_test
  SOURCES test_frames.cc depth_to_cloud_test.cc robot_filter_test.cc table_plane_test.cc clustering_test.cc
          target_test.cc perceive_test.cc shape_completion_test.cc completed_grasps_test.cc cluster_merge_test.cc
          tsdf_fusion_test.cc normals_test.cc mirror_completion_test.cc
  LIBS scn_perception scn_world scn_robot scn_planning scn_sim)
