# fmp: learned manipulator motion planning (Flow Motion Policy) — top-level build.
cmake_minimum_required(VERSION 3.22)
project(fmp VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FMP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FMP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FMP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FMP_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang; see scripts/fuzz.sh)" OFF)
if(FMP_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FMP_FUZZ needs clang (libFuzzer): configure with CXX=clang++, as scripts/fuzz.sh does")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(FmpTargets)

# --- third-party dependencies (all Debian 12 packages) ---------------------------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
# Bullet: the double-precision build only (see shared/ARCHITECTURE.md: mixing precisions is
# silent memory corruption). pkg-config gives -DBT_USE_DOUBLE_PRECISION with the libraries.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)

# --- code version for provenance (regenerated at every build, rewritten only on change) --
set(FMP_VERSION_CPP "${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp")
add_custom_target(fmp_version_file
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${FMP_VERSION_CPP}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/WriteVersion.cmake
  BYPRODUCTS ${FMP_VERSION_CPP}
  COMMENT "Recording the code version")

add_subdirectory(core)
add_subdirectory(db)
add_subdirectory(generator)
add_subdirectory(expert)
add_subdirectory(policy)
add_subdirectory(evaluator)
add_subdirectory(cli)
if(FMP_FUZZ)
  add_subdirectory(fuzz)
endif()

# --- the Python package (python/): pybind11 over the stage libraries, for Debian's python3 ---
# Found as /usr/bin/python3 (the interpreter with python3-numpy), whatever python3 PATH finds
# first; -DPython_EXECUTABLE=... builds it for another one (python/README.md).
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the fmp package is built for")
set(PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE FILEPATH "Python the fmp package is built for" FORCE)
find_package(pybind11 CONFIG QUIET)
set(FMP_PYTHON_DEFAULT OFF)
if(pybind11_FOUND AND NOT FMP_SANITIZE AND NOT FMP_FUZZ)
  set(FMP_PYTHON_DEFAULT ON)
endif()
option(FMP_BUILD_PYTHON "Build the fmp Python package (python/; needs pybind11-dev)" ${FMP_PYTHON_DEFAULT})
if(FMP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(FMP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(FMP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
