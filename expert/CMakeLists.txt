# fmp::expert — OMPL planners, the Ipopt trajectory optimiser, verification, batch jobs.
find_package(ompl REQUIRED)
pkg_check_modules(IPOPT REQUIRED ipopt)

fmp_stage_library(expert SOURCES
  src/batch.cpp
  src/expert.cpp
  src/optimizer.cpp
  src/planner.cpp)
# OMPL and Ipopt stay private to this stage (the evaluator reaches planners through it).
# pkg-config's ipopt flags carry -std=c++14, so only its include dirs and HAVE_CSTDDEF are used.
target_include_directories(fmp_expert SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS} ${IPOPT_INCLUDE_DIRS})
target_compile_definitions(fmp_expert PRIVATE HAVE_CSTDDEF)
target_link_directories(fmp_expert PUBLIC ${IPOPT_LIBRARY_DIRS})
target_link_libraries(fmp_expert
  PUBLIC fmp::core fmp::db fmp::generator nlohmann_json::nlohmann_json
  PRIVATE ${OMPL_LIBRARIES} ${IPOPT_LIBRARIES} Threads::Threads ${CMAKE_DL_LIBS})
