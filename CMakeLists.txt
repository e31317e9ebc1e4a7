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

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(SCN_BUILD_TESTS "Build the test suite" ON)
option(SCN_BUILD_SERVICE "Build the gRPC server and clients" ON)
option(SCN_BUILD_TORCH "Build the learned model (needs libtorch)" ON)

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
if(SCN_BUILD_TORCH)
  find_package(Torch REQUIRED)
endif()

add_subdirectory(core)
add_subdirectory(tools)

if(SCN_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
