// libFuzzer harness: a corrupted database file through what `fmp db info`, `fmp db check` and
// `fmp db query` do with it (read-only: the input is never migrated or repaired).
#include <sstream>

#include "fmp/core/error.h"
#include "fmp/db/database.h"
#include "fmp/db/inspect.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = fmp::fuzz::inputFile(data, size, ".db");
  try {
    fmp::db::Database db = fmp::db::Database::open(path, fmp::db::OpenMode::ReadOnly);
    std::ostringstream out;
    fmp::db::printInfo(fmp::db::describe(db), out);
    (void)fmp::db::check(db);
    (void)fmp::db::runQuery(db, "SELECT * FROM problems LIMIT 3", fmp::db::QueryFormat::Csv, out);
  } catch (const fmp::Error&) {
  }
  return 0;
}
