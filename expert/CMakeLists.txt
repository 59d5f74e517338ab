# fmp::expert — placeholder library until its issue lands.
fmp_stage_library(expert SOURCES src/expert.cpp)
target_link_libraries(fmp_expert PUBLIC fmp::core)
