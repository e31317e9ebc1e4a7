cmake_minimum_required(VERSION 3.22)
project(scenecollisionnet VERSION 0.1.0 LANGUAGES C CXX)

# Build policy: C++17, warnings on and clean, ccache when present. Heavy
# dependencies are found once here and linked by target only where needed.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

# ccache with the source tree as its base directory: paths inside the tree
# are hashed relative to the build folder, so a clone at another path (a
# clean CI clone, the image's /src) reuses what any other clone compiled.
find_program(CCACHE_PROGRAM ccache)
find_program(ENV_PROGRAM env)
if(CCACHE_PROGRAM AND ENV_PROGRAM)
  set(SCN_CCACHE_LAUNCHER ${ENV_PROGRAM} CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SCN_CCACHE_LAUNCHER})
  set(CMAKE_C_COMPILER_LAUNCHER ${SCN_CCACHE_LAUNCHER})
endif()

option(SCN_BUILD_TESTS "Build the test suite" ON)
option(SCN_BUILD_SERVICE "Build the gRPC server and clients" ON)
option(SCN_BUILD_TORCH "Build the libtorch network, trainer and evaluation (serving needs none)" ON)
option(SCN_BUILD_FUZZ "Build only the libFuzzer targets in fuzz/ (clang; scripts/fuzz.sh)" OFF)

# Project-wide warning flags, applied through an interface target so that
# third-party headers (imported targets, SYSTEM) stay quiet.
add_library(scn_warnings INTERFACE)
target_compile_options(scn_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-sign-compare)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(fcl REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_library(QHULL_R_LIB NAMES qhull_r REQUIRED)
find_path(QHULL_INCLUDE_DIR libqhull_r/libqhull_r.h REQUIRED)
find_package(OpenMP REQUIRED)
# The fuzz build is a separate clang build of the parsers and their targets.
if(SCN_BUILD_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
# scn_server with the libtorch learned checker (learned:device=cuda). AUTO
# links it only when the libtorch found has CUDA, so a CPU build's serving
# binaries stay free of libtorch (ServingBinariesDoNotLinkLibtorch).
set(SCN_LIBTORCH_CHECKER AUTO CACHE STRING
    "Link the libtorch learned checker into scn_server: ON, OFF or AUTO (when libtorch has CUDA)")
set(SCN_SERVER_LIBTORCH OFF)
if(SCN_BUILD_TORCH)
  find_package(Torch REQUIRED)
  if(SCN_LIBTORCH_CHECKER STREQUAL "AUTO")
    if(TORCH_CUDA_LIBRARIES OR TARGET torch_cuda)
      set(SCN_SERVER_LIBTORCH ON)
    endif()
  elseif(SCN_LIBTORCH_CHECKER)
    set(SCN_SERVER_LIBTORCH ON)
  endif()
elseif(SCN_LIBTORCH_CHECKER AND NOT SCN_LIBTORCH_CHECKER STREQUAL "AUTO")
  message(FATAL_ERROR "SCN_LIBTORCH_CHECKER=ON needs SCN_BUILD_TORCH=ON")
endif()
message(STATUS "scn_server links the libtorch learned checker: ${SCN_SERVER_LIBTORCH}")

# The model the project ships (models/ holds it alone; git history keeps the
# earlier ones). Tools default to it and tests load it through the generated
# header scn_shipped_model.h (target scn_shipped_model), so shipping a new
# model changes this line, the scripts' and deployment defaults, and the docs.
set(SCN_SHIPPED_MODEL "models/compact-v2/model.scnmodel")
configure_file(cmake/shipped_model.h.in ${PROJECT_BINARY_DIR}/generated/scn_shipped_model.h @ONLY)
add_library(scn_shipped_model INTERFACE)
target_include_directories(scn_shipped_model INTERFACE ${PROJECT_BINARY_DIR}/generated)

add_subdirectory(core)
add_subdirectory(viewer)
add_subdirectory(tools)
if(SCN_BUILD_SERVICE)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  add_subdirectory(proto)
  add_subdirectory(server)
  add_subdirectory(client)
  add_subdirectory(sim_driver)
  add_subdirectory(planner)
  add_subdirectory(bench)
endif()

if(SCN_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
