# CLI behaviour tests run against the built fmp binary.
find_program(FMP_BASH bash REQUIRED)
add_test(NAME cli_quiet
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/quiet_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_quiet PROPERTIES LABELS "unit" TIMEOUT 120)
