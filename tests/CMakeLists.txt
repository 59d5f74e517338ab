# GoogleTest suites, one <unit>_test.cpp per unit, discovered by CTest.
set(FMP_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

function(fmp_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE FMP_TEST_DATA_DIR="${FMP_TEST_DATA_DIR}"
                                             FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # common/fixtures.h
  fmp_apply_common(${name})
  set(labels unit)
  if(ARG_LABELS)
    set(labels ${ARG_LABELS})
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(core)
add_subdirectory(contract)
add_subdirectory(db)
add_subdirectory(generator)
add_subdirectory(expert)
add_subdirectory(policy)
add_subdirectory(evaluator)
add_subdirectory(slurm)
add_subdirectory(cli)
add_subdirectory(viewer)

# The sphere-model command as a user runs it: fits, reports, compares self collision with Bullet
# (a false free would exit 1) and writes a config a later load reads.
add_test(NAME cli_robot_spheres
         COMMAND fmp robot spheres --agreement 3000 --write-to ${CMAKE_CURRENT_BINARY_DIR}/ur5e_spheres.fmp.json)
set_tests_properties(cli_robot_spheres PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "false free 0.*wrote .*ur5e_spheres.fmp.json")
