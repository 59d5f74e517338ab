# fmp::generator — specs, CGAL meshes, scene assembly, point clouds, problems, shards, import/export.
find_package(CGAL REQUIRED)
find_package(yaml-cpp REQUIRED)

# The spec JSON Schema is compiled in, so `fmp` validates specs wherever it runs.
set(FMP_SPEC_SCHEMA "${PROJECT_SOURCE_DIR}/scenes/schema/spec.schema.json")
set(FMP_SPEC_SCHEMA_CPP "${CMAKE_CURRENT_BINARY_DIR}/generated/spec_schema.cpp")
add_custom_command(
  OUTPUT ${FMP_SPEC_SCHEMA_CPP}
  COMMAND ${CMAKE_COMMAND} -DIN=${FMP_SPEC_SCHEMA} -DOUT=${FMP_SPEC_SCHEMA_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
  DEPENDS ${FMP_SPEC_SCHEMA} ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
  COMMENT "Embedding the spec JSON Schema")

fmp_stage_library(generator SOURCES
  src/generate.cpp
  src/generator.cpp
  src/mesh_builder.cpp
  src/objects.cpp
  src/spec.cpp
  src/scene_store.cpp
  src/json_schema.cpp
  src/spec_checks.cpp
  src/spec_prompt.cpp
  src/gltf_export.cpp
  src/moveit_yaml.cpp
  src/scene_import.cpp
  src/point_cloud.cpp
  ${FMP_SPEC_SCHEMA_CPP})
target_link_libraries(fmp_generator
  PUBLIC fmp::core fmp::db nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp CGAL::CGAL PkgConfig::ASSIMP)
target_compile_definitions(fmp_generator PRIVATE FMP_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
