# fmp::core — errors, logging, seeding, robot model, kinematics, Bullet collision world.
fmp_stage_library(core SOURCES
  src/cache.cpp
  src/collision_world.cpp
  src/convex_decomposition.cpp
  src/ik.cpp
  src/kinematics.cpp
  src/log.cpp
  src/mesh_io.cpp
  src/robot_model.cpp
  src/hash.cpp
  src/job_runner.cpp
  src/path_metrics.cpp
  src/raycast.cpp
  src/self_collision.cpp
  src/shutdown.cpp
  src/sphere_checker.cpp
  src/sphere_model.cpp
  src/spherized_urdf.cpp
  src/srdf.cpp
  src/tessellate.cpp
  ${FMP_VERSION_CPP})
add_dependencies(fmp_core fmp_version_file)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
# HACD (convex pieces of concave link meshes) ships in libbullet-extras-dev.
find_library(FMP_HACD_LIBRARY NAMES HACD-float64 HACD)
if(NOT FMP_HACD_LIBRARY)
  message(FATAL_ERROR "HACD not found: install libbullet-extras-dev (scripts/setup.sh does)")
endif()
target_link_libraries(fmp_core
  PUBLIC Eigen3::Eigen spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::BULLET PkgConfig::URDFDOM PkgConfig::ASSIMP
          PkgConfig::TINYXML ${FMP_HACD_LIBRARY})
# CGAL simplifies large link meshes before they are decomposed. Its file is built on its own so
# CGAL's -frounding-math stays out of the other core sources (the sphere kernel above all).
find_package(CGAL REQUIRED)
add_library(fmp_core_cgal OBJECT src/mesh_simplify.cpp)
set_target_properties(fmp_core_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)
fmp_apply_common(fmp_core_cgal)
target_include_directories(fmp_core_cgal PRIVATE include)
target_link_libraries(fmp_core_cgal PRIVATE CGAL::CGAL Eigen3::Eigen)
target_sources(fmp_core PRIVATE $<TARGET_OBJECTS:fmp_core_cgal>)
# The sphere kernel is vectorised by the compiler; no clone may fuse multiply-adds, so the
# AVX-512, AVX2 and baseline clones and the one-lane path give the same answers bit for bit.
# -fno-math-errno lets sqrt vectorise (it changes no result, only errno for negative input).
set_source_files_properties(src/sphere_checker.cpp PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off;-fno-math-errno")
