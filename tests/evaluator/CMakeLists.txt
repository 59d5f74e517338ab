# evaluator tests: metrics, best-of-N selection, suites, resumable evaluation, reports.
fmp_add_test(evaluator_test
  SOURCES metrics_test.cpp best_of_n_test.cpp guidance_test.cpp suite_test.cpp evaluate_test.cpp report_test.cpp
    external_planner_test.cpp planner_spec_test.cpp
  LIBS fmp::evaluator)
# The OMPL benchmark export reads its output back with SQLite's own API (not an fmp database).
fmp_add_test(ompl_benchmark_test SOURCES ompl_benchmark_test.cpp LIBS fmp::evaluator PkgConfig::SQLITE3)
# Point clouds from files, the robot self-filter and planning on a cloud with the shipped model.
fmp_add_test(cloud_plan_test SOURCES cloud_plan_test.cpp LIBS fmp::evaluator)
# The failure breakdown: a known first contact (waypoint, segment, body, obstacle), path distance.
fmp_add_test(failure_breakdown_test SOURCES failure_breakdown_test.cpp LIBS fmp::evaluator)
target_include_directories(failure_breakdown_test PRIVATE ${PROJECT_SOURCE_DIR}/evaluator/src)
