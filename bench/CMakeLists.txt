# Google Benchmark programs; run them from the build tree, e.g. build/bench/core_bench.
add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE fmp::core benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(core_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(core_bench)

add_executable(generator_bench generator_bench.cpp)
target_link_libraries(generator_bench PRIVATE fmp::generator benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(generator_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(generator_bench)

add_executable(evaluator_bench evaluator_bench.cpp)
target_link_libraries(evaluator_bench PRIVATE fmp::evaluator benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(evaluator_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(evaluator_bench)

add_executable(policy_bench policy_bench.cpp)
target_link_libraries(policy_bench PRIVATE fmp::policy benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(policy_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(policy_bench)

add_executable(collision_bench collision_bench.cpp)
target_link_libraries(collision_bench PRIVATE fmp::generator benchmark::benchmark benchmark::benchmark_main)
target_include_directories(collision_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_compile_definitions(collision_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(collision_bench)

# Not a benchmark itself: the sphere model's false-collision rate on a database's scenes.
add_executable(sphere_fit_quality sphere_fit_quality.cpp)
target_link_libraries(sphere_fit_quality PRIVATE fmp::generator)
target_compile_definitions(sphere_fit_quality PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(sphere_fit_quality)

# Not a benchmark itself: writes the MoveIt-format problem set that scripts/bench_checkers.sh evaluates.
add_executable(moveit_set moveit_set.cpp)
target_link_libraries(moveit_set PRIVATE fmp::core)
target_include_directories(moveit_set PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_compile_definitions(moveit_set PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(moveit_set)

add_executable(planner_bench planner_bench.cpp)
target_link_libraries(planner_bench PRIVATE fmp::expert fmp::generator benchmark::benchmark benchmark::benchmark_main)
target_include_directories(planner_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_compile_definitions(planner_bench PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fmp_apply_common(planner_bench)
