# fmp::db — SQLite storage: RAII handle, schema and migrations, blobs, provenance, inspection.
fmp_stage_library(db SOURCES src/database.cpp src/schema.cpp src/blob.cpp src/provenance.cpp src/inspect.cpp
                     src/merge.cpp src/stats.cpp src/array_functions.cpp src/rows.cpp)
# Eigen appears in blob.h and nlohmann::json in stats.h, so they are public; SQLite stays
# behind the sources.
target_link_libraries(fmp_db PUBLIC fmp::core Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE PkgConfig::SQLITE3)
