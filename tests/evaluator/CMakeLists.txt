# evaluator tests: metrics, best-of-N selection, suites, resumable evaluation, reports.
fmp_add_test(evaluator_test
  SOURCES metrics_test.cpp best_of_n_test.cpp guidance_test.cpp suite_test.cpp evaluate_test.cpp report_test.cpp
  LIBS fmp::evaluator)
