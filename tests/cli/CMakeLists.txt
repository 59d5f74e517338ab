# CLI behaviour tests run against the built fmp binary.
find_program(FMP_BASH bash REQUIRED)
add_test(NAME cli_quiet
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/quiet_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_quiet PROPERTIES LABELS "unit" TIMEOUT 120)
add_test(NAME cli_stored_robot
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/stored_robot_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_stored_robot PROPERTIES LABELS "unit" TIMEOUT 120)
add_test(NAME cli_signals
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/signal_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_signals PROPERTIES LABELS "unit" TIMEOUT 900)
add_test(NAME cli_deadlines
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/deadline_test.sh $<TARGET_FILE:fmp>)
set_tests_properties(cli_deadlines PROPERTIES LABELS "unit" TIMEOUT 300)
add_test(NAME cli_query_example
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/query_example_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_query_example PROPERTIES LABELS "unit" TIMEOUT 120)
add_test(NAME cli_ablation
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/ablation_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_ablation PROPERTIES LABELS "unit" TIMEOUT 600)
add_test(NAME cli_generate_settings
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/generate_settings_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_generate_settings PROPERTIES LABELS "unit" TIMEOUT 300)

add_test(NAME cli_upgrade_v8
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/upgrade_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_upgrade_v8 PROPERTIES LABELS "unit" TIMEOUT 300)
add_test(NAME cli_ompl_benchmark
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/ompl_benchmark_test.sh $<TARGET_FILE:fmp>)
set_tests_properties(cli_ompl_benchmark PROPERTIES LABELS "unit" TIMEOUT 300)
add_test(NAME cli_plan_cloud
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/plan_cloud_test.sh $<TARGET_FILE:fmp>
                 ${PROJECT_SOURCE_DIR}/tests/data/specs/mini_table.json)
set_tests_properties(cli_plan_cloud PROPERTIES LABELS "unit" TIMEOUT 120)
add_test(NAME cli_robot_setup
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/robot_setup_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_robot_setup PROPERTIES LABELS "unit" TIMEOUT 120)
# The Panda's IK-heavy generation and the expert run 10-15x slower under the sanitizers.
if(FMP_SANITIZE)
  set(FMP_PANDA_TEST_TIMEOUT 900)
else()
  set(FMP_PANDA_TEST_TIMEOUT 300)
endif()
add_test(NAME cli_panda_pipeline
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/panda_pipeline_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_panda_pipeline PROPERTIES LABELS "unit" TIMEOUT ${FMP_PANDA_TEST_TIMEOUT})
add_test(NAME cli_heldout_hash
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/heldout_hash_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_heldout_hash PROPERTIES LABELS "unit" TIMEOUT ${FMP_PANDA_TEST_TIMEOUT})
add_test(NAME cli_panda_policy
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/panda_policy_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_panda_policy PROPERTIES LABELS "unit" TIMEOUT ${FMP_PANDA_TEST_TIMEOUT})
