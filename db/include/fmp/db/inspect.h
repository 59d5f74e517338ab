// Back-end of `fmp db info / query / check`: describe a database, print query results, verify it.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace fmp::db {

class Database;

/// Row count of one table.
struct TableCount {
  std::string table;
  int64_t rows = 0;
};

/// Summary of a database file for `fmp db info`.
struct DbInfo {
  std::string path;
  int schema_version = 0;
  std::string journal_mode;  ///< "wal" for databases fmp wrote
  int64_t page_count = 0;
  int64_t page_size = 0;           ///< bytes; file size is about page_count * page_size
  std::vector<TableCount> tables;  ///< every user table, by name
};

/// Reads the summary; works on read-only handles.
DbInfo describe(Database& db);

/// Prints `info` as "key: value" lines followed by one line per table.
void printInfo(const DbInfo& info, std::ostream& out);

/// Output format of runQuery.
enum class QueryFormat {
  Table,     ///< header, dashes, rows; columns padded to their widest cell; NULL prints as NULL
  Csv,       ///< RFC 4180 quoting ("" inside quoted fields), "\n" line ends; NULL is an empty field
  Json,      ///< an array of objects, one per line; NULL is null
  Markdown,  ///< a pipe table (header, |---|, rows) that pastes into a paper or an issue; NULL is
             ///< empty
};

/// "table", "csv", "json" or "markdown"; throws fmp::Error naming the value otherwise.
QueryFormat parseQueryFormat(const std::string& name);

/// Runs one SQL statement and prints its header and rows to `out` in `format`. A blob column
/// whose `<name>_shape` sibling is in the result prints as its array (nested JSON lists;
/// int32 for `*faces`, else float64 or float32 by the bytes per element) unless `raw_blobs`;
/// other blobs print as "<blob N bytes>" (Table, Csv, Markdown) or {"blob_bytes":N} (Json).
/// Reals print with the fewest digits that read back to the same double. Returns the number
/// of rows. Throws fmp::Error with SQLite's message for bad SQL (and for writes on a read-only
/// handle), and naming the column and row for an array whose bytes do not fit its shape.
int64_t runQuery(Database& db, const std::string& sql, QueryFormat format, std::ostream& out,
                 bool raw_blobs = false);

/// Result of check().
struct CheckReport {
  bool ok = true;                     ///< true when `problems` is empty
  std::vector<std::string> problems;  ///< one line per integrity error or foreign-key violation
};

/// Runs `PRAGMA integrity_check` and `PRAGMA foreign_key_check`; each violation is listed with
/// its table, rowid, column value and parent table. Works on read-only handles.
CheckReport check(Database& db);

}  // namespace fmp::db
