# The offline tool starts and every subcommand parses its flags.
add_test(NAME ScnSubcommandsStartAndPrintHelp
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scn_help_test.sh $<TARGET_FILE:scn>)
