# fmp::policy — placeholder library until its issue lands.
fmp_stage_library(policy SOURCES src/policy.cpp)
target_link_libraries(fmp_policy PUBLIC fmp::core nlohmann_json::nlohmann_json)
