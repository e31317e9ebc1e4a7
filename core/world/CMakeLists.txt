add_library(scn_world
  shapes.cc
  object_source.cc
  camera.cc
  renderer.cc
  collision.cc
  scene.cc
  queries.cc
  pair_generator.cc
  synthetic.cc
  query_object.cc
  dataset.cc
  pictures.cc
  label_check.cc
  workcell_layout.cc
  interleaved_pairs.cc
  pair.cc
)
target_link_libraries(scn_world
  PUBLIC scn_geometry scn_common
  PRIVATE scn_warnings fcl embree PkgConfig::ZSTD nlohmann_json::nlohmann_json Threads::Threads)
