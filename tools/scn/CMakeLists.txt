add_executable(scn main.cc)
target_link_libraries(scn PRIVATE scn_world CLI11::CLI11 spdlog::spdlog scn_warnings)
