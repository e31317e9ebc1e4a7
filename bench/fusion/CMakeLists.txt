# scn_bench_fusion: the wrist look's fusion (core/perception/tsdf_fusion.h)
# against the single external view on objects rendered by the simulated
# workcell: accuracy and coverage of the true surface, time per view; the
# frames can be dumped for the Open3D comparison (open3d_compare.cc, built
# by scripts/open3d_tsdf_compare.sh only, never by this tree).
add_executable(scn_bench_fusion main.cc)
target_link_libraries(scn_bench_fusion PRIVATE scn_perception scn_sim scn_planning scn_world
                      CLI11::CLI11 scn_warnings)
