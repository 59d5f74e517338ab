# fmp::evaluator — placeholder library until its issue lands.
fmp_stage_library(evaluator SOURCES src/evaluator.cpp)
target_link_libraries(fmp_evaluator PUBLIC fmp::core)
