// Database, Statement and Transaction: fmp's RAII wrapper over the SQLite C API.
#include "fmp/db/database.h"

#include <sqlite3.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <utility>

#include "array_functions.h"
#include "fmp/core/error.h"
#include "fmp/db/schema.h"

namespace fmp::db {
namespace {

// SQL quoted in messages is cut here; a migration script is hundreds of lines.
constexpr size_t kMaxSqlInMessage = 200;

std::string sqlForMessage(const std::string& sql) {
  if (sql.size() <= kMaxSqlInMessage) return sql;
  return sql.substr(0, kMaxSqlInMessage) + "...";
}

std::string fileOf(sqlite3* db) {
  const char* name = db != nullptr ? sqlite3_db_filename(db, "main") : nullptr;
  if (name == nullptr || *name == '\0') return ":memory:";
  return name;
}

std::string hex32(int64_t value) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", static_cast<unsigned>(static_cast<uint32_t>(value)));
  return buf;
}

// Runs a one-value query used while opening; the errors keep SQLite's message, which the
// caller turns into the "not an SQLite database" diagnosis.
int64_t queryInt(sqlite3* db, const char* sql, int* rc_out) {
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr);
  int64_t value = 0;
  if (rc == SQLITE_OK) {
    rc = sqlite3_step(stmt);
    if (rc == SQLITE_ROW) {
      value = sqlite3_column_int64(stmt, 0);
      rc = SQLITE_OK;
    } else if (rc == SQLITE_DONE) {
      rc = SQLITE_OK;
    }
  }
  sqlite3_finalize(stmt);
  *rc_out = rc;
  return value;
}

struct FileIdentity {
  int64_t application_id = 0;
  int64_t user_version = 0;
  int64_t schema_objects = 0;
};

FileIdentity readIdentity(sqlite3* db, const std::string& path) {
  FileIdentity id;
  const char* queries[] = {"PRAGMA application_id", "PRAGMA user_version",
                           "SELECT count(*) FROM sqlite_master"};
  int64_t* targets[] = {&id.application_id, &id.user_version, &id.schema_objects};
  for (size_t i = 0; i < 3; ++i) {
    int rc = SQLITE_OK;
    *targets[i] = queryInt(db, queries[i], &rc);
    if ((rc & 0xff) == SQLITE_NOTADB) {
      throw Error(path + ": not an SQLite database (" + sqlite3_errstr(rc) + ")");
    }
    if (rc != SQLITE_OK) {
      throw Error(path + ": cannot read the database header: " + sqlite3_errmsg(db));
    }
  }
  return id;
}

void validateIdentity(const FileIdentity& id, const std::string& path, bool read_only) {
  const bool ours = id.application_id == kApplicationId;
  if (!ours) {
    if (id.application_id != 0) {
      throw Error(path + ": not an fmp database (application_id " + hex32(id.application_id) +
                  ", expected " + hex32(kApplicationId) + ")");
    }
    if (id.schema_objects > 0) {
      throw Error(path + ": not an fmp database (application_id " + hex32(id.application_id) +
                  ", expected " + hex32(kApplicationId) + "; it already holds " +
                  std::to_string(id.schema_objects) + " schema object(s) of another program)");
    }
    if (read_only) {
      throw Error(path + ": not an fmp database (empty SQLite file); create it with `fmp db init " +
                  path + "`");
    }
    return;  // a new, empty file: migrate() fills it
  }
  if (id.user_version > kSchemaVersion) {
    throw Error(path + ": schema version " + std::to_string(id.user_version) +
                " is newer than this fmp build supports (" + std::to_string(kSchemaVersion) +
                "); upgrade fmp");
  }
  if (read_only && id.user_version < kSchemaVersion) {
    throw Error(path + ": schema version " + std::to_string(id.user_version) +
                " is older than this fmp build's (" + std::to_string(kSchemaVersion) +
                "); open it read-write once (`fmp db init " + path + "`) to migrate it");
  }
}

void execRaw(sqlite3* db, const std::string& path, const std::string& sql) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    std::string text = message != nullptr ? message : sqlite3_errstr(rc);
    sqlite3_free(message);
    throw Error(path + ": " + text + " (in SQL: " + sqlForMessage(sql) + ")");
  }
}

std::string queryText(sqlite3* db, const std::string& path, const char* sql) {
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr);
  std::string value;
  if (rc == SQLITE_OK && (rc = sqlite3_step(stmt)) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(stmt, 0);
    if (text != nullptr) value = reinterpret_cast<const char*>(text);
    rc = SQLITE_OK;
  }
  std::string error = rc == SQLITE_OK || rc == SQLITE_DONE ? "" : sqlite3_errmsg(db);
  sqlite3_finalize(stmt);
  if (!error.empty()) throw Error(path + ": " + error + " (in SQL: " + sql + ")");
  return value;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Statement

void Statement::Finalizer::operator()(sqlite3_stmt* stmt) const noexcept { sqlite3_finalize(stmt); }

Statement::Statement(sqlite3* db, sqlite3_stmt* stmt, std::string sql)
    : db_(db), stmt_(stmt), sql_(std::move(sql)) {}

Statement::Statement(Statement&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)),
      stmt_(std::move(other.stmt_)),
      sql_(std::move(other.sql_)),
      has_row_(std::exchange(other.has_row_, false)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    stmt_ = std::move(other.stmt_);
    db_ = std::exchange(other.db_, nullptr);
    sql_ = std::move(other.sql_);
    has_row_ = std::exchange(other.has_row_, false);
  }
  return *this;
}

Statement::~Statement() = default;

sqlite3_stmt* Statement::checked() const {
  if (!stmt_) throw Error("fmp::db::Statement: used after it was moved from");
  return stmt_.get();
}

void Statement::fail(const std::string& what, int rc) const {
  const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  throw Error(fileOf(db_) + ": " + what + ": " + message + " (in SQL: " + sqlForMessage(sql_) +
              ")");
}

void Statement::checkBind(int rc, int index) {
  if (rc == SQLITE_OK) return;
  fail("cannot bind parameter " + std::to_string(index) + " (statement has " +
           std::to_string(sqlite3_bind_parameter_count(stmt_.get())) + ")",
       rc);
}

void Statement::bind(int index, int64_t value) {
  checkBind(sqlite3_bind_int64(checked(), index, static_cast<sqlite3_int64>(value)), index);
}

void Statement::bind(int index, int value) { bind(index, static_cast<int64_t>(value)); }

void Statement::bind(int index, double value) {
  checkBind(sqlite3_bind_double(checked(), index, value), index);
}

void Statement::bind(int index, const std::string& value) {
  checkBind(sqlite3_bind_text64(checked(), index, value.data(), value.size(), SQLITE_TRANSIENT,
                                SQLITE_UTF8),
            index);
}

void Statement::bind(int index, const char* value) {
  if (value == nullptr) {
    bindNull(index);
    return;
  }
  checkBind(sqlite3_bind_text(checked(), index, value, -1, SQLITE_TRANSIENT), index);
}

void Statement::bind(int index, const std::vector<uint8_t>& value) {
  bindBlob(index, value.data(), value.size());
}

void Statement::bind(int index, const std::optional<int64_t>& value) {
  if (value) {
    bind(index, *value);
  } else {
    bindNull(index);
  }
}

void Statement::bindBlob(int index, const void* data, size_t size) {
  // A null pointer would bind NULL instead of an empty blob; an empty array is not NULL.
  static const uint8_t kEmpty = 0;
  const void* bytes = size == 0 ? &kEmpty : data;
  checkBind(sqlite3_bind_blob64(checked(), index, bytes, size, SQLITE_TRANSIENT), index);
}

void Statement::bindNull(int index) { checkBind(sqlite3_bind_null(checked(), index), index); }

void Statement::clearBindings() { sqlite3_clear_bindings(checked()); }

bool Statement::step() {
  sqlite3_stmt* stmt = checked();
  const int rc = sqlite3_step(stmt);
  if (rc == SQLITE_ROW) {
    has_row_ = true;
    return true;
  }
  has_row_ = false;
  if (rc == SQLITE_DONE) return false;
  // Keep SQLite's message before reset() replaces it.
  const std::string message = sqlite3_errmsg(db_);
  sqlite3_reset(stmt);
  throw Error(fileOf(db_) + ": " + message + " (in SQL: " + sqlForMessage(sql_) + ")");
}

void Statement::reset() {
  has_row_ = false;
  // reset() returns the last step's error code, which step() has already reported.
  sqlite3_reset(checked());
}

void Statement::run() {
  while (step()) {
  }
  reset();
}

int Statement::columnCount() const { return sqlite3_column_count(checked()); }

void Statement::checkColumn(int index) const {
  sqlite3_stmt* stmt = checked();
  if (!has_row_) {
    throw Error(fileOf(db_) + ": column " + std::to_string(index) +
                " read with no row ready; call step() first (in SQL: " + sqlForMessage(sql_) + ")");
  }
  const int count = sqlite3_column_count(stmt);
  if (index < 0 || index >= count) {
    throw Error(fileOf(db_) + ": column index " + std::to_string(index) + " out of range [0, " +
                std::to_string(count) + ") (in SQL: " + sqlForMessage(sql_) + ")");
  }
}

std::string Statement::columnName(int index) const {
  sqlite3_stmt* stmt = checked();
  const int count = sqlite3_column_count(stmt);
  if (index < 0 || index >= count) {
    throw Error(fileOf(db_) + ": column index " + std::to_string(index) + " out of range [0, " +
                std::to_string(count) + ") (in SQL: " + sqlForMessage(sql_) + ")");
  }
  const char* name = sqlite3_column_name(stmt, index);
  return name != nullptr ? name : "";
}

ColumnType Statement::columnType(int index) const {
  checkColumn(index);
  switch (sqlite3_column_type(stmt_.get(), index)) {
    case SQLITE_INTEGER:
      return ColumnType::Integer;
    case SQLITE_FLOAT:
      return ColumnType::Float;
    case SQLITE_TEXT:
      return ColumnType::Text;
    case SQLITE_BLOB:
      return ColumnType::Blob;
    default:
      return ColumnType::Null;
  }
}

bool Statement::columnIsNull(int index) const { return columnType(index) == ColumnType::Null; }

int64_t Statement::columnInt64(int index) const {
  checkColumn(index);
  return static_cast<int64_t>(sqlite3_column_int64(stmt_.get(), index));
}

double Statement::columnDouble(int index) const {
  checkColumn(index);
  return sqlite3_column_double(stmt_.get(), index);
}

std::string Statement::columnText(int index) const {
  checkColumn(index);
  const unsigned char* text = sqlite3_column_text(stmt_.get(), index);
  const int size = sqlite3_column_bytes(stmt_.get(), index);  // after column_text, as documented
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<size_t>(size));
}

std::vector<uint8_t> Statement::columnBlob(int index) const {
  checkColumn(index);
  const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt_.get(), index));
  const int size = sqlite3_column_bytes(stmt_.get(), index);
  if (data == nullptr || size <= 0) return {};
  return std::vector<uint8_t>(data, data + size);
}

// ---------------------------------------------------------------------------------------------
// Database

void Database::Closer::operator()(sqlite3* db) const noexcept {
  // close_v2 defers the close until outstanding statements are finalized instead of failing.
  sqlite3_close_v2(db);
}

Database::Database(sqlite3* handle, std::string path, bool read_only)
    : handle_(handle), path_(std::move(path)), read_only_(read_only) {}

Database::Database(Database&& other) noexcept = default;
Database& Database::operator=(Database&& other) noexcept = default;
Database::~Database() = default;

sqlite3* Database::checked() const {
  if (!handle_) throw Error("fmp::db::Database: used after it was moved from");
  return handle_.get();
}

Database Database::open(const std::string& path, OpenMode mode) {
  const bool read_only = mode == OpenMode::ReadOnly;
  if (path.empty()) throw Error("database path is empty");
  if (read_only && path != ":memory:") {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      throw Error(path + ": no such database file (a read-only open never creates one)");
    }
  }
  const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  Database db(raw, path, read_only);  // owns the handle even when open failed
  if (rc != SQLITE_OK) {
    const std::string message = raw != nullptr ? sqlite3_errmsg(raw) : sqlite3_errstr(rc);
    throw Error(path + ": cannot open database: " + message);
  }
  sqlite3_extended_result_codes(raw, 1);
  db.setBusyTimeout(kDefaultBusyTimeoutMs);

  // Identify the file before anything writes to it: WAL mode alone would modify a stranger's
  // database.
  validateIdentity(readIdentity(raw, path), path, read_only);

  execRaw(raw, path, "PRAGMA foreign_keys = ON");
  internal::registerArrayFunctions(raw);
  if (!read_only) {
    const std::string journal = queryText(raw, path, "PRAGMA journal_mode = WAL");
    if (journal != "wal" && journal != "memory") {
      throw Error(path + ": cannot switch to WAL journal mode (SQLite kept '" + journal +
                  "'); is the file on a file system without shared-memory support?");
    }
    // With WAL, NORMAL never corrupts; a power cut may only lose the last commits.
    execRaw(raw, path, "PRAGMA synchronous = NORMAL");
    migrate(db);
  }
  return db;
}

void Database::exec(const std::string& sql) { execRaw(checked(), path_, sql); }

Statement Database::prepare(const std::string& sql) {
  sqlite3* db = checked();
  sqlite3_stmt* raw = nullptr;
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), 0, &raw, &tail);
  if (rc != SQLITE_OK) {
    throw Error(path_ + ": " + sqlite3_errmsg(db) + " (in SQL: " + sqlForMessage(sql) + ")");
  }
  if (raw == nullptr) throw Error(path_ + ": no SQL statement in '" + sqlForMessage(sql) + "'");
  Statement statement(db, raw, sql);
  // Whatever follows the first statement must be empty (whitespace or comments): silently
  // ignoring a second statement would drop writes.
  const char* end = sql.data() + sql.size();
  if (tail != nullptr && tail < end) {
    sqlite3_stmt* rest = nullptr;
    const int rest_rc = sqlite3_prepare_v2(db, tail, static_cast<int>(end - tail), &rest, nullptr);
    const bool has_more = rest_rc != SQLITE_OK || rest != nullptr;
    sqlite3_finalize(rest);
    if (has_more) {
      throw Error(path_ + ": prepare() takes one SQL statement, got more; use exec() (in SQL: " +
                  sqlForMessage(sql) + ")");
    }
  }
  return statement;
}

int64_t Database::lastInsertId() const {
  return static_cast<int64_t>(sqlite3_last_insert_rowid(checked()));
}

int64_t Database::changes() const { return static_cast<int64_t>(sqlite3_changes64(checked())); }

int Database::schemaVersion() {
  int rc = SQLITE_OK;
  const int64_t version = queryInt(checked(), "PRAGMA user_version", &rc);
  if (rc != SQLITE_OK) {
    throw Error(path_ + ": cannot read PRAGMA user_version: " + sqlite3_errmsg(handle_.get()));
  }
  return static_cast<int>(version);
}

bool Database::inTransaction() const { return sqlite3_get_autocommit(checked()) == 0; }

void Database::setBusyTimeout(int milliseconds) {
  if (milliseconds < 0) {
    throw Error(path_ + ": busy timeout must be >= 0 ms, got " + std::to_string(milliseconds));
  }
  sqlite3_busy_timeout(checked(), milliseconds);
  busy_timeout_ms_ = milliseconds;
}

// ---------------------------------------------------------------------------------------------
// Transaction

Transaction::Transaction(Database& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
  if (committed_) return;
  sqlite3* raw = db_.nativeHandle();
  // SQLite may already have rolled back on its own (e.g. SQLITE_FULL); then there is nothing
  // left to undo.
  if (raw != nullptr && sqlite3_get_autocommit(raw) == 0) {
    sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::commit() {
  if (committed_) throw Error(db_.path() + ": transaction committed twice");
  db_.exec("COMMIT");
  committed_ = true;
}

}  // namespace fmp::db
