// Tests of fmp::db::Database, Statement and Transaction: opening rules, errors, RAII.
#include "fmp/db/database.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <sstream>
#include <type_traits>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/schema.h"

namespace fmp::db {
namespace {

using test::errorMessage;
using test::hasSubstr;
using test::queryInt;
using test::queryText;
using test::TempDir;

// Runs SQL on a raw SQLite connection, to craft files fmp itself would never write.
void rawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << text;
}

int64_t rawQueryInt(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  const int64_t value = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return value;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

TEST(DatabaseTest, CreateThenReopenHasCurrentSchemaAndWal) {
  TempDir dir;
  const std::string path = dir.file("new.db");
  {
    Database dut = Database::open(path);
    EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
    EXPECT_FALSE(dut.readOnly());
    EXPECT_EQ(dut.path(), path);
  }
  // What is on disk, read without fmp.
  EXPECT_EQ(rawQueryInt(path, "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(rawQueryInt(path, "PRAGMA application_id"), 0x464D5031);

  Database dut = Database::open(path);
  EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(queryText(dut, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(queryInt(dut, "PRAGMA foreign_keys"), 1);
  EXPECT_EQ(queryInt(dut, "PRAGMA busy_timeout"), 10000);
  EXPECT_EQ(queryInt(dut, "PRAGMA synchronous"), 1);  // NORMAL
  EXPECT_EQ(dut.busyTimeout(), kDefaultBusyTimeoutMs);
}

TEST(DatabaseTest, BusyTimeoutIsSettable) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  dut.setBusyTimeout(250);
  EXPECT_EQ(dut.busyTimeout(), 250);
  EXPECT_EQ(queryInt(dut, "PRAGMA busy_timeout"), 250);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { dut.setBusyTimeout(-1); }), "got -1"));
}

TEST(DatabaseTest, ForeignKeysAreEnforced) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  const int64_t run = test::insertRun(dut);
  const int64_t robot = test::insertRobot(dut, run);
  const std::string message = errorMessage([&] { test::insertProblem(dut, run, 999, robot); });
  EXPECT_TRUE(hasSubstr(message, "FOREIGN KEY constraint failed"));
  EXPECT_TRUE(hasSubstr(message, "INSERT INTO problems"));
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM problems"), 0);
  // With the scene present the same insert works.
  const int64_t scene = test::insertScene(dut, run);
  EXPECT_NO_THROW(test::insertProblem(dut, run, scene, robot));
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM problems"), 1);
}

TEST(DatabaseTest, TransactionRollsBackUnlessCommitted) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  {
    Transaction transaction(dut);
    test::insertRun(dut);
    EXPECT_TRUE(dut.inTransaction());
    EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 1);
  }
  EXPECT_FALSE(dut.inTransaction());
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 0);

  {
    Transaction transaction(dut);
    test::insertRun(dut);
    test::insertRun(dut);
    transaction.commit();
    EXPECT_TRUE(hasSubstr(errorMessage([&] { transaction.commit(); }), "committed twice"));
  }
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 2);

  // An exception leaving the scope rolls back too.
  try {
    Transaction transaction(dut);
    test::insertRun(dut);
    throw std::runtime_error("abort");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 2);
}

TEST(DatabaseTest, NestedTransactionIsAnError) {
  TempDir dir;
  Database dut = Database::open(dir.file("a.db"));
  Transaction outer(dut);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { Transaction inner(dut); }),
                        "cannot start a transaction within a transaction"));
}

TEST(DatabaseTest, ImmediateTransactionsSerializeWriters) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  Database first = Database::open(path);
  Database second = Database::open(path);
  second.setBusyTimeout(50);
  Transaction writing(first);
  // BEGIN IMMEDIATE takes the write lock at once, so the second writer waits and then fails
  // at BEGIN instead of half-way through its writes.
  const std::string message = errorMessage([&] { Transaction other(second); });
  EXPECT_TRUE(hasSubstr(message, "database is locked"));
  EXPECT_TRUE(hasSubstr(message, path));
  // Readers are not blocked by a WAL writer.
  EXPECT_EQ(queryInt(second, "SELECT count(*) FROM runs"), 0);
}

TEST(DatabaseTest, StatementIsMoveOnly) {
  static_assert(!std::is_copy_constructible_v<Statement>);
  static_assert(!std::is_copy_assignable_v<Statement>);
  static_assert(std::is_nothrow_move_constructible_v<Statement>);
  static_assert(std::is_nothrow_move_assignable_v<Statement>);
  static_assert(!std::is_copy_constructible_v<Database>);
  static_assert(!std::is_copy_constructible_v<Transaction>);

  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  Statement a = db.prepare("SELECT 42");
  Statement b = std::move(a);
  EXPECT_FALSE(a.valid());  // NOLINT(bugprone-use-after-move): the moved-from state is tested
  EXPECT_TRUE(b.valid());
  EXPECT_EQ(b.sql(), "SELECT 42");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { a.step(); }), "moved from"));
  ASSERT_TRUE(b.step());
  EXPECT_EQ(b.columnInt64(0), 42);

  Statement c = db.prepare("SELECT 1");
  c = std::move(b);
  c.reset();
  ASSERT_TRUE(c.step());
  EXPECT_EQ(c.columnInt64(0), 42);
  EXPECT_FALSE(c.step());

  // A statement keeps working after its Database object is moved.
  Statement d = db.prepare("SELECT count(*) FROM runs");
  Database moved = std::move(db);
  ASSERT_TRUE(d.step());
  EXPECT_EQ(d.columnInt64(0), 0);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db.exec("SELECT 1"); }), "moved from"));
}

TEST(DatabaseTest, BindsAndReadsEveryType) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  Statement dut = db.prepare("SELECT ?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, typeof(?5) AS kind, ?9, ?10");
  dut.bind(1, 5);  // int literal: not ambiguous
  dut.bind(2, int64_t{1} << 40);
  dut.bind(3, 0.125);
  dut.bind(4, std::string("text"));
  dut.bind(5, std::vector<uint8_t>{0x00, 0xFF, 0x10});
  dut.bindNull(6);
  dut.bind(7, std::optional<int64_t>{});
  dut.bind(8, "literal");
  dut.bindBlob(9, nullptr, 0);
  dut.bind(10, std::optional<int64_t>{-3});
  ASSERT_TRUE(dut.step());
  EXPECT_EQ(dut.columnCount(), 11);
  EXPECT_EQ(dut.columnName(8), "kind");
  EXPECT_EQ(dut.columnType(0), ColumnType::Integer);
  EXPECT_EQ(dut.columnInt64(0), 5);
  EXPECT_EQ(dut.columnInt64(1), int64_t{1099511627776});
  EXPECT_EQ(dut.columnType(2), ColumnType::Float);
  EXPECT_EQ(dut.columnDouble(2), 0.125);
  EXPECT_EQ(dut.columnType(3), ColumnType::Text);
  EXPECT_EQ(dut.columnText(3), "text");
  EXPECT_EQ(dut.columnType(4), ColumnType::Blob);
  EXPECT_EQ(dut.columnBlob(4), (std::vector<uint8_t>{0x00, 0xFF, 0x10}));
  EXPECT_TRUE(dut.columnIsNull(5));
  EXPECT_EQ(dut.columnType(5), ColumnType::Null);
  EXPECT_TRUE(dut.columnIsNull(6));
  EXPECT_EQ(dut.columnText(7), "literal");
  EXPECT_EQ(dut.columnText(8), "blob");
  EXPECT_EQ(dut.columnType(9), ColumnType::Blob);  // empty, but not NULL
  EXPECT_TRUE(dut.columnBlob(9).empty());
  EXPECT_EQ(dut.columnInt64(10), -3);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { dut.columnInt64(11); }), "out of range [0, 11)"));
  EXPECT_FALSE(dut.step());
  EXPECT_TRUE(hasSubstr(errorMessage([&] { dut.columnInt64(0); }), "no row ready"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { dut.bind(12, 1); }), "cannot bind parameter 12"));
}

TEST(DatabaseTest, StepErrorsNameTheSqlAndSqliteMessage) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  Database db = Database::open(path);
  Statement dut =
      db.prepare("INSERT INTO runs (kind, settings_json, started_at) VALUES ('x', '{}', 'now')");
  const std::string message = errorMessage([&] { dut.run(); });
  EXPECT_TRUE(hasSubstr(message, path));
  EXPECT_TRUE(hasSubstr(message, "NOT NULL constraint failed: runs.code_version"));
  EXPECT_TRUE(hasSubstr(message, "INSERT INTO runs (kind"));
}

TEST(DatabaseTest, PrepareTakesExactlyOneStatement) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db.prepare("SELECT 1; SELECT 2"); }),
                        "takes one SQL statement"));
  EXPECT_NO_THROW(db.prepare("SELECT 1; -- trailing comment\n"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { db.prepare("SELEC 1"); }), "syntax error"));
  db.exec("CREATE TEMP TABLE t (a); INSERT INTO t VALUES (1); INSERT INTO t VALUES (2);");
  EXPECT_EQ(db.lastInsertId(), 2);
  db.exec("UPDATE t SET a = a + 1");
  EXPECT_EQ(db.changes(), 2);
  EXPECT_EQ(queryInt(db, "SELECT sum(a) FROM t"), 5);
}

TEST(DatabaseTest, TextFileIsNotAnSqliteDatabase) {
  TempDir dir;
  const std::string path = dir.file("notes.txt");
  const std::string content = "this is a plain text file, long enough to have a header? no.\n";
  std::ofstream(path) << content;
  EXPECT_EQ(errorMessage([&] { Database::open(path); }),
            path + ": not an SQLite database (file is not a database)");
  EXPECT_EQ(errorMessage([&] { Database::open(path, OpenMode::ReadOnly); }),
            path + ": not an SQLite database (file is not a database)");
  EXPECT_EQ(readFile(path), content);  // untouched
}

TEST(DatabaseTest, ForeignSqliteFileIsNotAnFmpDatabase) {
  TempDir dir;
  const std::string path = dir.file("other.db");
  rawExec(path, "CREATE TABLE accounts (id INTEGER PRIMARY KEY, owner TEXT);");
  EXPECT_EQ(rawQueryInt(path, "PRAGMA application_id"), 0);
  const std::string message = errorMessage([&] { Database::open(path); });
  EXPECT_TRUE(hasSubstr(message, path + ": not an fmp database"));
  EXPECT_TRUE(hasSubstr(message, "application_id 0x00000000, expected 0x464D5031"));
  // Nothing was written: no migration, no switch to WAL.
  EXPECT_EQ(rawQueryInt(path, "SELECT count(*) FROM sqlite_master"), 1);
  EXPECT_EQ(rawQueryInt(path, "PRAGMA user_version"), 0);
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));

  const std::string claimed = dir.file("claimed.db");
  rawExec(claimed, "PRAGMA application_id = 1234;");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { Database::open(claimed); }),
                        claimed + ": not an fmp database (application_id 0x000004D2"));
}

TEST(DatabaseTest, NewerSchemaVersionIsRejected) {
  TempDir dir;
  const std::string path = dir.file("future.db");
  { Database::open(path); }
  rawExec(path, "PRAGMA user_version = 99;");
  const std::string expected = path +
                               ": schema version 99 is newer than this fmp build supports (" +
                               std::to_string(kSchemaVersion) + "); upgrade fmp";
  EXPECT_EQ(errorMessage([&] { Database::open(path); }), expected);
  EXPECT_EQ(errorMessage([&] { Database::open(path, OpenMode::ReadOnly); }), expected);
  EXPECT_EQ(rawQueryInt(path, "PRAGMA user_version"), 99);
}

TEST(DatabaseTest, ReadOnlyRejectsWrites) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  {
    Database db = Database::open(path);
    test::insertRun(db);
  }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  EXPECT_TRUE(dut.readOnly());
  EXPECT_EQ(dut.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 1);
  EXPECT_TRUE(hasSubstr(errorMessage([&] { test::insertRun(dut); }),
                        "attempt to write a readonly database"));
  EXPECT_THROW(dut.exec("DELETE FROM runs"), fmp::Error);
  EXPECT_EQ(queryInt(dut, "SELECT count(*) FROM runs"), 1);
}

TEST(DatabaseTest, ReadOnlyNeedsAnExistingCurrentFmpFile) {
  TempDir dir;
  const std::string missing = dir.file("missing.db");
  EXPECT_EQ(errorMessage([&] { Database::open(missing, OpenMode::ReadOnly); }),
            missing + ": no such database file (a read-only open never creates one)");
  EXPECT_FALSE(std::filesystem::exists(missing));

  const std::string empty = dir.file("empty.db");
  std::ofstream(empty).close();
  EXPECT_TRUE(hasSubstr(errorMessage([&] { Database::open(empty, OpenMode::ReadOnly); }),
                        empty + ": not an fmp database (empty SQLite file)"));

  // An fmp file at an older version must be migrated read-write first.
  const std::string old = dir.file("old.db");
  rawExec(old, "PRAGMA application_id = 1179471921; CREATE TABLE runs (id INTEGER);");
  const std::string message = errorMessage([&] { Database::open(old, OpenMode::ReadOnly); });
  EXPECT_TRUE(hasSubstr(message, old + ": schema version 0 is older than this fmp build's (" +
                                     std::to_string(kSchemaVersion) + ")"));
  EXPECT_TRUE(hasSubstr(message, "fmp db init"));
}

TEST(DatabaseTest, UnopenablePathNamesThePath) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/a.db");
  const std::string message = errorMessage([&] { Database::open(path); });
  EXPECT_TRUE(hasSubstr(message, path + ": cannot open database"));
}

}  // namespace
}  // namespace fmp::db
