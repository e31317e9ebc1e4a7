# The offline tool starts and every subcommand parses its flags.
add_test(NAME ScnSubcommandsStartAndPrintHelp
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scn_help_test.sh $<TARGET_FILE:scn>)

# An operating point set by hand is stored and marked; a bad one writes nothing.
add_test(NAME ScnStoreModelSetsThreshold
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/store_model_threshold_test.sh $<TARGET_FILE:scn>
                 ${PROJECT_SOURCE_DIR}/${SCN_SHIPPED_MODEL})
