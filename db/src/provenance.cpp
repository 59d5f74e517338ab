// beginRun / endRun: the runs rows that give every data row its provenance.
#include "fmp/db/provenance.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>

#include "fmp/core/error.h"
#include "fmp/core/version.h"
#include "fmp/db/database.h"

namespace fmp::db {

std::string utcNow() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const auto millis = duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::time_t seconds = system_clock::to_time_t(now);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buf[80];  // room for any int the compiler imagines in the fields
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(millis));
  return buf;
}

std::string hostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "unknown";
  return buf;
}

int64_t beginRun(Database& db, const RunInfo& info) {
  if (info.kind.empty()) throw Error(db.path() + ": runs.kind: must not be empty");
  const std::string settings = info.settings_json.empty() ? "{}" : info.settings_json;
  if (!nlohmann::json::accept(settings)) {
    const std::string shown = settings.size() > 80 ? settings.substr(0, 80) + "..." : settings;
    throw Error(db.path() + ": runs.settings_json: not valid JSON: '" + shown + "'");
  }
  Statement insert = db.prepare(
      "INSERT INTO runs (kind, code_version, seed, settings_json, host, started_at, status, note, "
      "pid) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, 'running', ?7, ?8) RETURNING id");
  insert.bind(1, info.kind);
  insert.bind(2, codeVersion());
  insert.bind(3, info.seed);
  insert.bind(4, settings);
  insert.bind(5, hostName());
  insert.bind(6, utcNow());
  if (info.note.empty()) {
    insert.bindNull(7);
  } else {
    insert.bind(7, info.note);
  }
  insert.bind(8, static_cast<int64_t>(::getpid()));
  if (!insert.step()) throw Error(db.path() + ": INSERT INTO runs returned no id");
  const int64_t id = insert.columnInt64(0);
  insert.run();  // finish the statement so it releases its write
  return id;
}

void endRun(Database& db, int64_t run_id, const std::string& status) {
  if (status != "done" && status != "failed" && status != "interrupted") {
    throw Error(db.path() +
                ": runs.status: a run ends as 'done', 'failed' or 'interrupted', got '" + status +
                "'");
  }
  Statement update =
      db.prepare("UPDATE runs SET status = ?1, ended_at = ?2 WHERE id = ?3 AND status = 'running'");
  update.bind(1, status);
  update.bind(2, utcNow());
  update.bind(3, run_id);
  update.run();
  if (db.changes() == 1) return;

  Statement find = db.prepare("SELECT status FROM runs WHERE id = ?1");
  find.bind(1, run_id);
  if (!find.step()) throw Error(db.path() + ": runs.id: no run with id " + std::to_string(run_id));
  throw Error(db.path() + ": runs.status: run " + std::to_string(run_id) +
              " has already ended as '" + find.columnText(0) + "'");
}

std::vector<RunRow> listRuns(Database& db) {
  std::vector<RunRow> rows;
  Statement st = db.prepare(
      "SELECT id, kind, status, coalesce(host, ''), started_at, coalesce(ended_at, ''), "
      "code_version, coalesce(note, ''), pid "
      "FROM runs ORDER BY id");
  while (st.step()) {
    RunRow r;
    r.id = st.columnInt64(0);
    r.kind = st.columnText(1);
    r.status = st.columnText(2);
    r.host = st.columnText(3);
    r.started_at = st.columnText(4);
    r.ended_at = st.columnText(5);
    r.code_version = st.columnText(6);
    r.note = st.columnText(7);
    if (!st.columnIsNull(8)) r.pid = st.columnInt64(8);
    rows.push_back(std::move(r));
  }
  return rows;
}

bool processAlive(int64_t pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

namespace {

/// Ends a run still 'running' as 'interrupted', appending `note` to its note.
void markInterrupted(Database& db, int64_t run_id, const std::string& note) {
  Statement up = db.prepare(
      "UPDATE runs SET status = 'interrupted', ended_at = ?1, note = coalesce(note || '; ', '') || "
      "?2 "
      "WHERE id = ?3 AND status = 'running'");
  up.bind(1, utcNow());
  up.bind(2, note);
  up.bind(3, run_id);
  up.run();
}

}  // namespace

std::vector<int64_t> endStaleRuns(Database& db) {
  std::vector<int64_t> ended;
  const std::string host = hostName();
  for (const RunRow& r : listRuns(db)) {
    if (r.status != "running" || r.host != host || !r.pid || processAlive(*r.pid)) continue;
    markInterrupted(db, r.id,
                    "ended by fmp db runs --end-stale: process " + std::to_string(*r.pid) + " on " +
                        host + " is gone");
    ended.push_back(r.id);
  }
  return ended;
}

std::vector<int64_t> endRunningRuns(Database& db, const std::string& why) {
  std::vector<int64_t> ended;
  Transaction transaction(db);
  for (const RunRow& r : listRuns(db)) {
    if (r.status != "running") continue;
    markInterrupted(db, r.id, "ended by fmp db runs --end-running: " + why);
    ended.push_back(r.id);
  }
  transaction.commit();
  return ended;
}

}  // namespace fmp::db
