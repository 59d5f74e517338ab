// Tests of fmp::db inspection: describe, runQuery output formats and check().
#include "fmp/db/inspect.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/blob.h"
#include "fmp/db/database.h"
#include "fmp/db/schema.h"

namespace fmp::db {
namespace {

using test::errorMessage;
using test::hasSubstr;
using test::TempDir;

// A table exercising every storage class, a comma, quotes, a newline and an empty blob.
void fillSample(Database& db) {
  db.exec(
      "CREATE TABLE sample (id INTEGER, name TEXT, v REAL, b BLOB, n);"
      "INSERT INTO sample VALUES (1, 'plain', 1.5, x'010203', NULL);"
      "INSERT INTO sample VALUES (2, 'a,b', -0.25, NULL, 'say \"hi\"');"
      "INSERT INTO sample VALUES (3, 'line1' || char(10) || 'line2', 3.0, x'', 7);");
}

const char* kSampleQuery = "SELECT id, name, v, b, n AS note FROM sample ORDER BY id";

std::string query(Database& db, const std::string& sql, QueryFormat format, int64_t* rows) {
  std::ostringstream out;
  *rows = runQuery(db, sql, format, out);
  return out.str();
}

TEST(InspectTest, CsvQuotesPerRfc4180) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillSample(db);
  int64_t rows = -1;
  EXPECT_EQ(query(db, kSampleQuery, QueryFormat::Csv, &rows),
            "id,name,v,b,note\n"
            "1,plain,1.5,<blob 3 bytes>,\n"
            "2,\"a,b\",-0.25,,\"say \"\"hi\"\"\"\n"
            "3,\"line1\nline2\",3.0,<blob 0 bytes>,7\n");
  EXPECT_EQ(rows, 3);
}

TEST(InspectTest, TableAlignsColumns) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillSample(db);
  int64_t rows = -1;
  EXPECT_EQ(query(db, kSampleQuery, QueryFormat::Table, &rows),
            "id  name          v      b               note\n"
            "--  ------------  -----  --------------  --------\n"
            "1   plain         1.5    <blob 3 bytes>  NULL\n"
            "2   a,b           -0.25  NULL            say \"hi\"\n"
            "3   line1\\nline2  3.0    <blob 0 bytes>  7\n");
  EXPECT_EQ(rows, 3);
}

TEST(InspectTest, JsonIsAnArrayOfObjects) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillSample(db);
  int64_t rows = -1;
  EXPECT_EQ(query(db, kSampleQuery, QueryFormat::Json, &rows),
            "[\n"
            "{\"id\":1,\"name\":\"plain\",\"v\":1.5,\"b\":{\"blob_bytes\":3},\"note\":null},\n"
            "{\"id\":2,\"name\":\"a,b\",\"v\":-0.25,\"b\":null,\"note\":\"say \\\"hi\\\"\"},\n"
            "{\"id\":3,\"name\":\"line1\\nline2\",\"v\":3.0,\"b\":{\"blob_bytes\":0},\"note\":7}\n"
            "]\n");
  EXPECT_EQ(rows, 3);
  EXPECT_EQ(query(db, "SELECT 1 AS a, 2 AS a", QueryFormat::Json, &rows),
            "[\n{\"a\":1,\"a_2\":2}\n]\n");
}

TEST(InspectTest, EmptyResultsPrintOnlyTheHeader) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  int64_t rows = -1;
  EXPECT_EQ(query(db, "SELECT id, kind FROM runs", QueryFormat::Csv, &rows), "id,kind\n");
  EXPECT_EQ(rows, 0);
  EXPECT_EQ(query(db, "SELECT id, kind FROM runs", QueryFormat::Table, &rows),
            "id  kind\n--  ----\n");
  EXPECT_EQ(query(db, "SELECT id, kind FROM runs", QueryFormat::Json, &rows), "[]\n");
}

TEST(InspectTest, RealsPrintWithTheFewestDigitsThatRoundTrip) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  int64_t rows = -1;
  EXPECT_EQ(query(db, "SELECT 0.1, 1.0/3.0, 1e300, 2.0, 9e999", QueryFormat::Csv, &rows),
            "0.1,1.0/3.0,1e300,2.0,9e999\n0.1,0.3333333333333333,1e+300,2.0,inf\n");
  // Whole numbers keep their digits (the shortest round trip of 10 is "1e+01").
  EXPECT_EQ(
      query(db, "SELECT 10.0 AS a, 50.0 AS b, -120.0 AS c, 123456.5 AS d, 1e-7 AS e, 36.7 AS f",
            QueryFormat::Csv, &rows),
      "a,b,c,d,e,f\n10.0,50.0,-120.0,123456.5,1e-07,36.7\n");
}

TEST(InspectTest, QueryOnReadOnlyHandleWorksAndSqlErrorsAreReported) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  {
    Database db = Database::open(path);
    test::insertRun(db);
  }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  int64_t rows = -1;
  EXPECT_EQ(query(dut, "SELECT id, kind, status FROM runs", QueryFormat::Csv, &rows),
            "id,kind,status\n1,test,running\n");
  EXPECT_EQ(rows, 1);
  std::ostringstream out;
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { runQuery(dut, "SELECT * FROM nope", QueryFormat::Csv, out); }),
                "no such table: nope"));
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { runQuery(dut, "DELETE FROM runs", QueryFormat::Table, out); }),
                "attempt to write a readonly database"));
  EXPECT_EQ(test::queryInt(dut, "SELECT count(*) FROM runs"), 1);
}

// Arrays as the schema stores them: a float64 [2,3] matrix, a float32 vector, int32 faces.
void fillArrays(Database& db) {
  db.exec(
      "CREATE TABLE arrays (id INTEGER, m BLOB, m_shape TEXT, p BLOB, p_shape TEXT, mesh_faces "
      "BLOB, mesh_faces_shape TEXT)");
  Statement insert = db.prepare("INSERT INTO arrays VALUES (1, ?1, ?2, ?3, ?4, ?5, ?6)");
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, -0.5;
  bindArray(insert, 1, 2, encodeF64Matrix(m));
  bindArray(insert, 3, 4, encodeF32({0.25f, -1.0f}, {2}));
  bindArray(insert, 5, 6, encodeI32Faces({Eigen::Vector3i(0, 1, 2), Eigen::Vector3i(2, 1, 3)}));
  insert.run();
}

TEST(InspectTest, ArrayFunctionsDecodeKnownArrays) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillArrays(db);
  int64_t rows = -1;
  EXPECT_EQ(query(db,
                  "SELECT fmp_array(m, m_shape) AS m, fmp_array(p, p_shape) AS p, "
                  "fmp_array(mesh_faces, mesh_faces_shape, 'int32') AS f FROM arrays",
                  QueryFormat::Csv, &rows),
            "m,p,f\n\"[[1.0,2.0,3.0],[4.0,5.0,-0.5]]\",\"[0.25,-1.0]\",\"[[0,1,2],[2,1,3]]\"\n");
  EXPECT_EQ(query(db,
                  "SELECT fmp_at(m, m_shape, 1, 2), fmp_at(m, m_shape, 4), fmp_at(p, p_shape, 1) "
                  "FROM arrays",
                  QueryFormat::Csv, &rows),
            "\"fmp_at(m, m_shape, 1, 2)\",\"fmp_at(m, m_shape, 4)\",\"fmp_at(p, p_shape, "
            "1)\"\n-0.5,5.0,-1.0\n");
  // JSON that SQLite's own functions read.
  EXPECT_EQ(query(db, "SELECT json_extract(fmp_array(m, m_shape), '$[1][0]') AS v FROM arrays",
                  QueryFormat::Csv, &rows),
            "v\n4.0\n");
}

TEST(InspectTest, ArrayFunctionErrorsNameTheProblem) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillArrays(db);
  int64_t rows = -1;
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          query(db, "SELECT fmp_array(m, '[4,4]') FROM arrays", QueryFormat::Csv,
                                &rows);
                        }),
                        "fmp_array: blob has 48 bytes, which is neither 4 nor 8 bytes for each of "
                        "the 16 elements of shape [4,4]"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          query(db, "SELECT fmp_array(m, m_shape, 'float16') FROM arrays",
                                QueryFormat::Csv, &rows);
                        }),
                        "fmp_array: unknown dtype 'float16'"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          query(db, "SELECT fmp_array(m, 'x') FROM arrays", QueryFormat::Csv,
                                &rows);
                        }),
                        "shape must be a JSON array of non-negative integers, got 'x'"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          query(db, "SELECT fmp_at(m, m_shape, 2, 0) FROM arrays", QueryFormat::Csv,
                                &rows);
                        }),
                        "fmp_at: index [2][0] is outside shape [2,3]"));
  // The message names the result row and the column that calls the function.
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          query(db, "SELECT id, fmp_array(m, '[4,4]') FROM arrays",
                                QueryFormat::Table, &rows);
                        }),
                        "(at result row 1, column 'fmp_array(m, '[4,4]')')"));
}

TEST(InspectTest, QueriesShowArraysBesideTheirShapesUnlessRaw) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  fillArrays(db);
  std::ostringstream json, raw, markdown;
  runQuery(db, "SELECT id, m, m_shape, mesh_faces, mesh_faces_shape FROM arrays", QueryFormat::Json,
           json);
  EXPECT_EQ(json.str(),
            "[\n{\"id\":1,\"m\":[[1.0,2.0,3.0],[4.0,5.0,-0.5]],\"m_shape\":\"[2,3]\",\"mesh_"
            "faces\":[[0,1,2],[2,1,3]],"
            "\"mesh_faces_shape\":\"[2,3]\"}\n]\n");
  runQuery(db, "SELECT id, m, m_shape FROM arrays", QueryFormat::Json, raw, /*raw_blobs=*/true);
  EXPECT_EQ(raw.str(), "[\n{\"id\":1,\"m\":{\"blob_bytes\":48},\"m_shape\":\"[2,3]\"}\n]\n");
  runQuery(db, "SELECT id, p, p_shape, 'a|b' AS t FROM arrays", QueryFormat::Markdown, markdown);
  EXPECT_EQ(markdown.str(),
            "| id | p | p_shape | t |\n|---|---|---|---|\n| 1 | [0.25,-1.0] | [2] | a\\|b |\n");
  // A shape that does not fit names the column and the row.
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          std::ostringstream out;
                          runQuery(db, "SELECT m, '[5]' AS m_shape FROM arrays", QueryFormat::Table,
                                   out);
                        }),
                        "column 'm', row 1: blob has 48 bytes"));
  EXPECT_EQ(parseQueryFormat("markdown"), QueryFormat::Markdown);
  EXPECT_TRUE(hasSubstr(errorMessage([] { parseQueryFormat("xml"); }),
                        "--format xml: expected table, csv, json or markdown"));
}

TEST(InspectTest, DescribeListsSchemaJournalAndTableCounts) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  {
    Database db = Database::open(path);
    const int64_t run = test::insertRun(db);
    test::insertRun(db);
    test::insertScene(db, run);
  }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  const DbInfo info = describe(dut);
  EXPECT_EQ(info.path, path);
  EXPECT_EQ(info.schema_version, kSchemaVersion);
  EXPECT_EQ(info.journal_mode, "wal");
  EXPECT_GT(info.page_count, 0);
  EXPECT_EQ(info.page_size, 4096);
  std::vector<std::string> names;
  for (const auto& table : info.tables) names.push_back(table.table);
  EXPECT_EQ(names, (std::vector<std::string>{"diversity_results", "eval_results", "eval_runs",
                                             "models", "problems", "robots", "runs", "scenes",
                                             "specs", "suite_problems", "suites", "trajectories"}));
  const auto rowsOf = [&](const std::string& name) {
    for (const auto& table : info.tables) {
      if (table.table == name) return table.rows;
    }
    return int64_t{-1};
  };
  EXPECT_EQ(rowsOf("runs"), 2);
  EXPECT_EQ(rowsOf("scenes"), 1);
  EXPECT_EQ(rowsOf("problems"), 0);

  std::ostringstream out;
  printInfo(info, out);
  EXPECT_TRUE(hasSubstr(
      out.str(), "schema_version: " + std::to_string(kSchemaVersion) + "\njournal_mode: wal\n"));
  EXPECT_TRUE(hasSubstr(out.str(), "  runs               2\n"));
}

TEST(InspectTest, CheckPassesOnAHealthyDatabase) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  const int64_t run = test::insertRun(db);
  test::insertProblem(db, run, test::insertScene(db, run), test::insertRobot(db, run));
  const CheckReport report = check(db);
  EXPECT_TRUE(report.ok);
  EXPECT_TRUE(report.problems.empty());
}

TEST(InspectTest, CheckReportsForeignKeyViolations) {
  TempDir dir;
  const std::string path = dir.file("a.db");
  {
    Database db = Database::open(path);
    const int64_t run = test::insertRun(db);
    const int64_t robot = test::insertRobot(db, run);
    db.exec("PRAGMA foreign_keys = OFF");
    test::insertProblem(db, run, /*scene_id=*/41, robot);
    db.exec(
        "INSERT INTO trajectories (run_id, problem_id, planner, status) "
        "VALUES (7, 1, 'rrtc', 'timeout')");
  }
  Database dut = Database::open(path, OpenMode::ReadOnly);
  const CheckReport report = check(dut);
  EXPECT_FALSE(report.ok);
  std::vector<std::string> problems = report.problems;
  std::sort(problems.begin(), problems.end());
  EXPECT_EQ(problems, (std::vector<std::string>{
                          "foreign key: problems rowid 1: scene_id = 41 has no row in scenes",
                          "foreign key: trajectories rowid 1: run_id = 7 has no row in runs",
                      }));
}

}  // namespace
}  // namespace fmp::db
