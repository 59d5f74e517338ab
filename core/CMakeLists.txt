# fmp::core — errors, logging, seeding, robot model, kinematics, Bullet collision world.
fmp_stage_library(core SOURCES
  src/collision_world.cpp
  src/ik.cpp
  src/kinematics.cpp
  src/log.cpp
  src/mesh_io.cpp
  src/robot_model.cpp
  src/hash.cpp
  src/path_metrics.cpp
  src/raycast.cpp
  src/self_collision.cpp
  src/tessellate.cpp
  ${FMP_VERSION_CPP})
add_dependencies(fmp_core fmp_version_file)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
target_link_libraries(fmp_core
  PUBLIC Eigen3::Eigen spdlog::spdlog fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::BULLET PkgConfig::URDFDOM PkgConfig::ASSIMP
          PkgConfig::TINYXML)
