# fmp::generator — placeholder library until its issue lands.
fmp_stage_library(generator SOURCES src/generator.cpp)
target_link_libraries(fmp_generator PUBLIC fmp::core)
