add_subdirectory(scn)
