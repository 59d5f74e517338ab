# db tests: one <unit>_test.cpp per unit of db/ (raw SQLite is used to craft foreign files).
fmp_add_test(database_test SOURCES database_test.cpp LIBS fmp::db PkgConfig::SQLITE3)
fmp_add_test(schema_test SOURCES schema_test.cpp LIBS fmp::db PkgConfig::SQLITE3)
fmp_add_test(blob_test SOURCES blob_test.cpp LIBS fmp::db)
fmp_add_test(provenance_test SOURCES provenance_test.cpp LIBS fmp::db fmp::core)
fmp_add_test(inspect_test SOURCES inspect_test.cpp LIBS fmp::db)
fmp_add_test(merge_test SOURCES merge_test.cpp LIBS fmp::db PkgConfig::SQLITE3)
fmp_add_test(stats_test SOURCES stats_test.cpp LIBS fmp::db)
fmp_add_test(rows_test SOURCES rows_test.cpp LIBS fmp::db)
