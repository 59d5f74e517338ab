// RAII SQLite handle, prepared statements and transaction guard for fmp databases.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace fmp::db {

/// How `Database::open` treats the file.
enum class OpenMode {
  ReadWrite,  ///< create if missing, migrate to the current schema, WAL journal
  ReadOnly,   ///< SQLITE_OPEN_READONLY; the file must exist and already be at the current schema
};

/// SQLite's storage class of one result value.
enum class ColumnType { Integer, Float, Text, Blob, Null };

/// Default time a connection waits for another process's lock before failing.
constexpr int kDefaultBusyTimeoutMs = 10000;

/// A prepared statement; move-only, finalized by its destructor.
///
/// Parameter indices are 1-based (as in SQLite), column indices 0-based. A Statement must not be
/// used from two threads at once. It may outlive its Database object (the connection closes
/// when its last statement is finalized), but not be used after that. Every failure throws
/// fmp::Error naming the database file, the SQL and SQLite's message.
class Statement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  /// Binds a 64-bit integer to parameter `index` (1-based).
  void bind(int index, int64_t value);
  /// Binds an int (so `bind(1, 5)` is not ambiguous); stored as a 64-bit integer.
  void bind(int index, int value);
  /// Binds a double; NaN is stored as NULL by SQLite.
  void bind(int index, double value);
  /// Binds text (UTF-8); the bytes are copied.
  void bind(int index, const std::string& value);
  /// Binds text (UTF-8, NUL-terminated); the bytes are copied. A null pointer binds NULL.
  void bind(int index, const char* value);
  /// Binds a blob; the bytes are copied.
  void bind(int index, const std::vector<uint8_t>& value);
  /// Binds the integer, or NULL when `value` is empty.
  void bind(int index, const std::optional<int64_t>& value);
  /// Binds `size` bytes from `data` as a blob (copied); `data` may be null when `size` is 0.
  void bindBlob(int index, const void* data, size_t size);
  /// Binds NULL.
  void bindNull(int index);
  /// Resets every parameter to NULL.
  void clearBindings();

  /// Advances one row. Returns true when a row is ready to read, false when the statement is
  /// done. Throws fmp::Error (with the SQL and SQLite's message) on any error, including a
  /// lock still held by another connection after the busy timeout.
  bool step();
  /// Rewinds the statement so it can run again; bindings are kept.
  void reset();
  /// Steps to completion (ignoring result rows) and then resets, ready for new bindings.
  void run();

  /// Number of result columns (0 for statements that return no data).
  int columnCount() const;
  /// Name of result column `index` (the alias when the SQL gives one).
  std::string columnName(int index) const;
  /// Storage class of column `index` in the current row.
  ColumnType columnType(int index) const;
  /// True when column `index` of the current row is NULL.
  bool columnIsNull(int index) const;
  /// Column `index` as an integer (SQLite's conversion rules; NULL reads as 0).
  int64_t columnInt64(int index) const;
  /// Column `index` as a double (NULL reads as 0.0).
  double columnDouble(int index) const;
  /// Column `index` as UTF-8 text (NULL reads as "").
  std::string columnText(int index) const;
  /// Column `index` as bytes (NULL reads as empty).
  std::vector<uint8_t> columnBlob(int index) const;

  /// The SQL this statement was prepared from.
  const std::string& sql() const { return sql_; }
  /// False for a moved-from statement; using one throws fmp::Error.
  bool valid() const { return stmt_ != nullptr; }

 private:
  friend class Database;
  struct Finalizer {
    void operator()(sqlite3_stmt* stmt) const noexcept;
  };
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string sql);
  sqlite3_stmt* checked() const;
  void checkColumn(int index) const;
  void checkBind(int rc, int index);
  [[noreturn]] void fail(const std::string& what, int rc) const;

  sqlite3* db_ = nullptr;  // not owned; kept for error messages
  std::unique_ptr<sqlite3_stmt, Finalizer> stmt_;
  std::string sql_;
  bool has_row_ = false;
};

/// An open fmp database file; move-only, closed by its destructor.
///
/// One Database per thread: SQLite connections are not shared between threads here. Several
/// processes may open the same file; writers serialize through `Transaction` (BEGIN IMMEDIATE)
/// and wait up to the busy timeout for each other.
class Database {
 public:
  /// Opens (and in ReadWrite mode creates and migrates) the database at `path`.
  ///
  /// ReadWrite: creates the file if missing, checks it is an fmp database, sets WAL journal
  /// mode, `synchronous=NORMAL`, `foreign_keys=ON`, the busy timeout (kDefaultBusyTimeoutMs),
  /// and applies every pending migration (schema.h), stamping `application_id`.
  /// ReadOnly: the file must exist and be an fmp database at exactly kSchemaVersion; nothing is
  /// written. Throws fmp::Error naming `path` when the file is not SQLite, is an SQLite file of
  /// another application, has a schema newer than this build (or older, in ReadOnly mode), or
  /// is missing in ReadOnly mode.
  static Database open(const std::string& path, OpenMode mode = OpenMode::ReadWrite);

  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  /// Runs one or more `;`-separated statements without results. Throws fmp::Error with the
  /// path, SQLite's message and (the start of) the SQL.
  void exec(const std::string& sql);
  /// Prepares exactly one statement; trailing statements are an error (use exec for those).
  Statement prepare(const std::string& sql);

  /// Rowid of the last successful INSERT on this connection.
  int64_t lastInsertId() const;
  /// Rows changed by the last INSERT/UPDATE/DELETE on this connection.
  int64_t changes() const;
  /// The path given to open().
  const std::string& path() const { return path_; }
  /// `PRAGMA user_version` as stored in the file now.
  int schemaVersion();
  /// True when opened with OpenMode::ReadOnly.
  bool readOnly() const { return read_only_; }
  /// True while a transaction is open on this connection.
  bool inTransaction() const;

  /// Sets how long (milliseconds, >= 0) to wait for another connection's lock.
  void setBusyTimeout(int milliseconds);
  /// The busy timeout in milliseconds.
  int busyTimeout() const { return busy_timeout_ms_; }

  /// The raw connection, for db/ internals that need SQLite calls this class does not wrap.
  sqlite3* nativeHandle() const { return handle_.get(); }

 private:
  struct Closer {
    void operator()(sqlite3* db) const noexcept;
  };
  Database(sqlite3* handle, std::string path, bool read_only);
  sqlite3* checked() const;

  std::unique_ptr<sqlite3, Closer> handle_;
  std::string path_;
  bool read_only_ = false;
  int busy_timeout_ms_ = kDefaultBusyTimeoutMs;
};

/// Transaction guard: BEGIN IMMEDIATE on construction (takes the write lock at once, so writers
/// from several processes serialize instead of failing mid-transaction), ROLLBACK on
/// destruction unless `commit()` succeeded. Not copyable or movable; never throws from its
/// destructor.
class Transaction {
 public:
  /// Begins the transaction; throws fmp::Error if one is already open or the lock is not
  /// obtained within the busy timeout.
  explicit Transaction(Database& db);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  /// Commits; throws fmp::Error on failure, after which the destructor still rolls back.
  /// Calling it twice is an error.
  void commit();

 private:
  Database& db_;
  bool committed_ = false;
};

}  // namespace fmp::db
