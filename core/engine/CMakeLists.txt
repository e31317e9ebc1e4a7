# The collision-query interface, robot-configuration queries over any
# checker, and the learned checker: torch-free inference on packed weights,
# AVX-512 kernels chosen at run time.
add_library(scn_engine
  collision_checker.cc
  robot_checker.cc
  robot_trajectories.cc
  learned_checker.cc
  learned_inputs.cc
  random_model.cc
  internal/engine_net.cc
  internal/kernels_generic.cc
)
target_link_libraries(scn_engine
  PUBLIC scn_geometry scn_robot scn_common absl::status absl::statusor
  PRIVATE scn_warnings absl::str_format)

# scn_model_format gives the model file reader and the input grouping;
# scn_world the synthetic pair random_model.cc calibrates on.
target_link_libraries(scn_engine PUBLIC scn_model_format
                      PRIVATE scn_world Threads::Threads absl::strings absl::inlined_vector)

# The portable kernels are the fallback on CPUs without AVX-512: -O3 lets
# the compiler vectorise them for the baseline target.
set_source_files_properties(internal/kernels_generic.cc PROPERTIES COMPILE_OPTIONS "-O3")
# Only these files get x86 vector flags; they run after a CPU check.
include(CheckCXXCompilerFlag)
set(SCN_AVX512_FLAGS -mavx512f -mavx512bw -mavx512dq -mavx512vl -mavx512bf16 -mfma)
string(REPLACE ";" " " SCN_AVX512_FLAGS_STR "${SCN_AVX512_FLAGS}")
check_cxx_compiler_flag("${SCN_AVX512_FLAGS_STR}" SCN_CXX_HAS_AVX512BF16)
if(SCN_CXX_HAS_AVX512BF16 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(scn_engine PRIVATE internal/kernels_avx512.cc internal/kernels_avx2.cc)
  set_source_files_properties(internal/kernels_avx512.cc PROPERTIES
    COMPILE_OPTIONS "${SCN_AVX512_FLAGS};-O3")
  set_source_files_properties(internal/kernels_avx2.cc PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mfma;-O3;-ffp-contract=fast")
  target_compile_definitions(scn_engine PRIVATE SCN_HAVE_X86_KERNELS)
endif()
