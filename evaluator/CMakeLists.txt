# fmp::evaluator — suites, planners under one interface, best-of-N, metrics, eval runs, reports.
fmp_stage_library(evaluator SOURCES
  src/evaluator.cpp
  src/metrics.cpp
  src/best_of_n.cpp
  src/diversity.cpp
  src/planners.cpp
  src/external_planner.cpp
  src/guidance.cpp
  src/suite.cpp
  src/evaluate.cpp
  src/report.cpp
  src/failure_report.cpp
  src/ompl_benchmark.cpp
  src/view.cpp
  src/cloud_plan.cpp)
target_link_libraries(fmp_evaluator PUBLIC fmp::core fmp::db fmp::generator fmp::expert fmp::policy
                                           nlohmann_json::nlohmann_json
                      PRIVATE spdlog::spdlog)
# fmp view copies the viewer's page and three.js from the source tree (FMP_VIEWER_DIR overrides).
target_compile_definitions(fmp_evaluator PRIVATE FMP_VIEWER_DIR="${PROJECT_SOURCE_DIR}/viewer")
