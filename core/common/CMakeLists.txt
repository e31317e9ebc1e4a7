add_library(scn_common
  parallel_for.cc
  progress.cc
  png_writer.cc
  plot.cc
  bar_chart.cc
  contact_sheet.cc
  file_io.cc
  openmp_env.cc
  child_process.cc
)
target_include_directories(scn_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(scn_common
  PUBLIC absl::status absl::statusor absl::strings Eigen3::Eigen Threads::Threads
  PRIVATE scn_warnings PkgConfig::PNG)
