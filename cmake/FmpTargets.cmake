# Helpers that give every fmp target the same warnings, sanitizers and layout.
set(FMP_WARNINGS -Wall -Wextra -Wconversion -Wnon-virtual-dtor)

function(fmp_apply_common target)
  target_compile_options(${target} PRIVATE ${FMP_WARNINGS})
  if(FMP_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(FMP_FUZZ)
    # Coverage for libFuzzer in every fmp object; the harnesses add libFuzzer itself.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# fmp_stage_library(<stage> SOURCES ... ) -> target fmp_<stage>, alias fmp::<stage>
function(fmp_stage_library stage)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(fmp_${stage} STATIC ${ARG_SOURCES})
  add_library(fmp::${stage} ALIAS fmp_${stage})
  target_include_directories(fmp_${stage} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  set_target_properties(fmp_${stage} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  fmp_apply_common(fmp_${stage})
  if(FMP_SANITIZE OR FMP_FUZZ)
    target_link_options(fmp_${stage} INTERFACE -fsanitize=address,undefined)
  endif()
endfunction()
