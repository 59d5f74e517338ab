# fmp::db — SQLite storage: RAII handle, schema and migrations, blobs, provenance, inspection.
fmp_stage_library(db SOURCES src/database.cpp src/schema.cpp src/blob.cpp src/provenance.cpp src/inspect.cpp)
# Eigen appears in blob.h, so it is public; SQLite and JSON stay behind the sources.
target_link_libraries(fmp_db PUBLIC fmp::core Eigen3::Eigen PRIVATE PkgConfig::SQLITE3 nlohmann_json::nlohmann_json)
