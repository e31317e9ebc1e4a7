# The offline tool starts and every subcommand parses its flags.
add_test(NAME ScnSubcommandsStartAndPrintHelp
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scn_help_test.sh $<TARGET_FILE:scn>)

# An operating point set by hand is stored and marked; a bad one writes nothing.
# scn registers store-model and model-info only when it is compiled with
# SCN_HAVE_TORCH (tools/scn/main.cc), which tools/scn/CMakeLists.txt decides.
get_target_property(scn_definitions scn COMPILE_DEFINITIONS)
if("SCN_HAVE_TORCH=1" IN_LIST scn_definitions)
  add_test(NAME ScnStoreModelSetsThreshold
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/store_model_threshold_test.sh $<TARGET_FILE:scn>
                   ${PROJECT_SOURCE_DIR}/${SCN_SHIPPED_MODEL})
endif()
