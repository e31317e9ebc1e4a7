# The episode viewer (index.html + viewer.js): src/main.js with three.js,
# @mcap/core, fzstd and protobufjs from viewer/node_modules (npm ci, pinned
# by package-lock.json; scripts/install_deps.sh) bundled offline by
# Debian's esbuild into BUILD/viewer, which `scn view` serves and a browser
# can open from disk. Without esbuild or the packages there is no bundle
# and the browser test fails, saying so.
find_program(SCN_ESBUILD esbuild)
set(SCN_VIEWER_DIR ${CMAKE_BINARY_DIR}/viewer CACHE INTERNAL "the built viewer")
set(_node_modules ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
if(SCN_ESBUILD AND EXISTS ${_node_modules}/three AND EXISTS ${_node_modules}/@mcap/core)
  add_custom_command(
    OUTPUT ${SCN_VIEWER_DIR}/viewer.js ${SCN_VIEWER_DIR}/index.html
    COMMAND ${SCN_ESBUILD} ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js --bundle --format=iife
            --minify --log-level=warning --outfile=${SCN_VIEWER_DIR}/viewer.js
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/index.html
            ${SCN_VIEWER_DIR}/index.html
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js ${CMAKE_CURRENT_SOURCE_DIR}/index.html
            ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "esbuild: the episode viewer"
    VERBATIM)
  add_custom_target(scn_viewer ALL DEPENDS ${SCN_VIEWER_DIR}/viewer.js ${SCN_VIEWER_DIR}/index.html)
else()
  message(WARNING "no esbuild or viewer/node_modules (scripts/install_deps.sh): the viewer is not built")
  add_custom_target(scn_viewer)
endif()
