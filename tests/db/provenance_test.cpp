// Tests of fmp::db provenance: runs rows record code version, host, seed, settings and times.
#include "fmp/db/provenance.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ctime>
#include <regex>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/core/version.h"
#include "fmp/db/database.h"

namespace fmp::db {
namespace {

using test::errorMessage;
using test::hasSubstr;
using test::TempDir;

const std::regex kIso8601Utc(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3}Z)");

// Seconds since the epoch of a utcNow() string (milliseconds dropped).
std::time_t parseUtc(const std::string& text) {
  std::tm tm{};
  EXPECT_NE(strptime(text.c_str(), "%Y-%m-%dT%H:%M:%S", &tm), nullptr) << text;
  return timegm(&tm);
}

TEST(ProvenanceTest, UtcNowIsIso8601NearTheSystemClock) {
  const std::time_t before = std::time(nullptr);
  const std::string now = utcNow();
  const std::time_t after = std::time(nullptr);
  EXPECT_TRUE(std::regex_match(now, kIso8601Utc)) << now;
  EXPECT_GE(parseUtc(now), before);
  EXPECT_LE(parseUtc(now), after);
}

TEST(ProvenanceTest, BeginRunRecordsCodeVersionHostSeedSettingsAndStart) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  RunInfo info;
  info.kind = "generate";
  info.seed = 42;
  info.settings_json = R"({"points_per_scene":4096})";
  info.note = "fmp generate --seed 42";
  const std::string before = utcNow();
  const int64_t id = beginRun(db, info);
  const std::string after = utcNow();

  Statement row = db.prepare(
      "SELECT kind, code_version, seed, settings_json, host, started_at, ended_at, status, note "
      "FROM runs WHERE id = ?1");
  row.bind(1, id);
  ASSERT_TRUE(row.step());
  EXPECT_EQ(row.columnText(0), "generate");
  EXPECT_EQ(row.columnText(1), std::string(fmp::codeVersion()));
  EXPECT_FALSE(row.columnText(1).empty());
  EXPECT_EQ(row.columnInt64(2), 42);
  EXPECT_EQ(row.columnText(3), R"({"points_per_scene":4096})");
  EXPECT_EQ(row.columnText(4), hostName());
  EXPECT_NE(row.columnText(4), "");
  const std::string started = row.columnText(5);
  EXPECT_TRUE(std::regex_match(started, kIso8601Utc)) << started;
  EXPECT_LE(before, started);  // fixed-width ISO-8601 sorts as time does
  EXPECT_LE(started, after);
  EXPECT_TRUE(row.columnIsNull(6));
  EXPECT_EQ(row.columnText(7), "running");
  EXPECT_EQ(row.columnText(8), "fmp generate --seed 42");
  EXPECT_FALSE(row.step());
}

TEST(ProvenanceTest, EndRunRecordsStatusAndEndTimeOnce) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  const int64_t id = beginRun(db, {"expert", std::nullopt, "", ""});
  endRun(db, id, "done");

  Statement row = db.prepare(
      "SELECT status, started_at, ended_at, seed, settings_json, note "
      "FROM runs WHERE id = ?1");
  row.bind(1, id);
  ASSERT_TRUE(row.step());
  EXPECT_EQ(row.columnText(0), "done");
  EXPECT_TRUE(std::regex_match(row.columnText(2), kIso8601Utc)) << row.columnText(2);
  EXPECT_LE(row.columnText(1), row.columnText(2));
  EXPECT_TRUE(row.columnIsNull(3));    // no seed given
  EXPECT_EQ(row.columnText(4), "{}");  // empty settings stored as an empty object
  EXPECT_TRUE(row.columnIsNull(5));    // empty note stored as NULL

  EXPECT_EQ(
      errorMessage([&] { endRun(db, id, "failed"); }),
      db.path() + ": runs.status: run " + std::to_string(id) + " has already ended as 'done'");
  EXPECT_EQ(errorMessage([&] { endRun(db, 999, "done"); }),
            db.path() + ": runs.id: no run with id 999");
  const int64_t other = beginRun(db, {"eval", 1, "{}", ""});
  EXPECT_TRUE(hasSubstr(errorMessage([&] { endRun(db, other, "running"); }), "got 'running'"));
  endRun(db, other, "interrupted");
  EXPECT_EQ(test::queryText(db, "SELECT status FROM runs WHERE id = " + std::to_string(other)),
            "interrupted");
}

TEST(ProvenanceTest, StaleRunsOfDeadProcessesAreEndedAndLiveOnesAreLeft) {
  TempDir dir;
  Database db = Database::open(dir.file("runs.db"));
  const int64_t live = beginRun(db, {"generate", 1, "{}", ""});
  // A process that has exited: its pid is free (reaped), so nothing answers kill(pid, 0).
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_FALSE(processAlive(child));
  EXPECT_TRUE(processAlive(::getpid()));
  const int64_t dead = beginRun(db, {"expert", 2, "{}", "batch"});
  db.exec("UPDATE runs SET pid = " + std::to_string(child) + " WHERE id = " + std::to_string(dead));
  const int64_t elsewhere = beginRun(db, {"eval", 3, "{}", ""});
  db.exec("UPDATE runs SET pid = " + std::to_string(child) +
          ", host = 'another-node' WHERE id = " + std::to_string(elsewhere));
  const int64_t done = beginRun(db, {"train", 4, "{}", ""});
  endRun(db, done, "done");

  const std::vector<RunRow> before = listRuns(db);
  ASSERT_EQ(before.size(), 4u);
  ASSERT_TRUE(before[0].pid.has_value());
  EXPECT_EQ(*before[0].pid, ::getpid());
  EXPECT_EQ(before[0].host, hostName());

  EXPECT_EQ(endStaleRuns(db), std::vector<int64_t>{dead});
  const std::vector<RunRow> after = listRuns(db);
  EXPECT_EQ(after[0].status, "running");      // this process: alive
  EXPECT_EQ(after[1].status, "interrupted");  // its process is gone
  EXPECT_FALSE(after[1].ended_at.empty());
  EXPECT_EQ(after[1].note, "batch; ended by fmp db runs --end-stale: process " +
                               std::to_string(child) + " on " + hostName() + " is gone");
  EXPECT_EQ(after[2].status, "running");  // another host: nothing here can tell
  EXPECT_EQ(after[3].status, "done");
  EXPECT_TRUE(endStaleRuns(db).empty());  // once
  // Under the file's lock nothing writes it: every run still 'running' ends, any host.
  EXPECT_EQ(endRunningRuns(db, "requeued").size(), 2u);
  const std::vector<RunRow> ended = listRuns(db);
  EXPECT_EQ(ended[0].status, "interrupted");
  EXPECT_EQ(ended[2].status, "interrupted");
  EXPECT_EQ(ended[2].note.substr(ended[2].note.size() - 44),
            "ended by fmp db runs --end-running: requeued");
  EXPECT_EQ(ended[3].status, "done");
  EXPECT_TRUE(endRunningRuns(db, "again").empty());
  (void)live;
}

TEST(ProvenanceTest, BeginRunRejectsBadInput) {
  TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  EXPECT_EQ(errorMessage([&] {
              beginRun(db, {"train", 1, "{not json", ""});
            }),
            db.path() + ": runs.settings_json: not valid JSON: '{not json'");
  EXPECT_EQ(errorMessage([&] {
              beginRun(db, {"", 1, "{}", ""});
            }),
            db.path() + ": runs.kind: must not be empty");
  EXPECT_EQ(test::queryInt(db, "SELECT count(*) FROM runs"), 0);
}

}  // namespace
}  // namespace fmp::db
