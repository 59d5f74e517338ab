# libFuzzer harnesses (FMP_FUZZ=ON, clang only): every fmp library is built with coverage,
# AddressSanitizer and UBSan; each harness links libFuzzer's main. scripts/fuzz.sh builds,
# seeds and runs them.
set(FMP_FUZZERS)
function(fmp_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  fmp_apply_common(${name}_fuzz)
  target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name}_fuzz PRIVATE FMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name}_fuzz PRIVATE ${ARG_LIBS})
  set(FMP_FUZZERS ${FMP_FUZZERS} ${name}_fuzz PARENT_SCOPE)
endfunction()

fmp_fuzzer(spec LIBS fmp::generator)
fmp_fuzzer(moveit LIBS fmp::generator)
fmp_fuzzer(urdf LIBS fmp::core)
fmp_fuzzer(model LIBS fmp::policy)
fmp_fuzzer(blob LIBS fmp::db)
fmp_fuzzer(db LIBS fmp::db)
add_custom_target(fuzzers DEPENDS ${FMP_FUZZERS})
