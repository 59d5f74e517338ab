# The fmp Python package: the compiled module fmp._fmp (pybind11) and the pure-Python fmp/,
# assembled in build/python/fmp so that build/python is the one folder to put on sys.path.
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "FMP_BUILD_PYTHON needs pybind11: install pybind11-dev python3-pybind11 "
                      "(scripts/setup.sh does), or configure with -DFMP_BUILD_PYTHON=OFF")
endif()

set(FMP_PYTHON_PACKAGE_DIR "${CMAKE_CURRENT_BINARY_DIR}/fmp")

# NO_EXTRAS: no link-time optimisation of the stage libraries (minutes of linking for nothing
# the hot loops need: they are already compiled with -O2/-O3).
pybind11_add_module(fmp_python MODULE NO_EXTRAS
  src/module.cpp
  src/robot.cpp
  src/checker.cpp
  src/data.cpp
  src/evaluate.cpp
  src/policy.cpp
  src/dataset.cpp)
set_target_properties(fmp_python PROPERTIES
  OUTPUT_NAME _fmp
  LIBRARY_OUTPUT_DIRECTORY "${FMP_PYTHON_PACKAGE_DIR}"
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# fmp::evaluator (fmp.evaluate) brings fmp::policy and so LibTorch, Debian's libtorch 1.13, the
# one python3-torch loads too; no Torch header is included here.
target_link_libraries(fmp_python PRIVATE fmp::core fmp::db fmp::generator fmp::policy fmp::evaluator
                                         nlohmann_json::nlohmann_json)
# The stage libraries' symbols stay inside the module (no clash with another extension's fmt,
# spdlog or Eigen in the same process, PyTorch's above all).
target_link_options(fmp_python PRIVATE "LINKER:--exclude-libs,ALL")
target_compile_definitions(fmp_python PRIVATE
  FMP_DEFAULT_URDF="${PROJECT_SOURCE_DIR}/robots/ur5e/ur5e.urdf")
fmp_apply_common(fmp_python)

# The pure-Python files, copied beside the module at every build where they changed.
set(FMP_PYTHON_SOURCES fmp/__init__.py fmp/torch.py)
set(copied)
foreach(file ${FMP_PYTHON_SOURCES})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/${file}")
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/${file}" "${out}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${file}"
    COMMENT "Copying python/${file} into the build's package")
  list(APPEND copied "${out}")
endforeach()
add_custom_target(fmp_python_files ALL DEPENDS ${copied})
add_dependencies(fmp_python fmp_python_files)
