// Provenance: the `runs` row every stage opens before writing and closes when it ends.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fmp::db {

class Database;

/// What a run declares about itself when it begins.
struct RunInfo {
  std::string kind;             ///< stage: "generate", "expert", "train", "eval", "import", "merge"
  std::optional<int64_t> seed;  ///< global seed of the run, if it uses randomness
  std::string settings_json;    ///< the stage's full Settings as JSON; empty means "{}"
  std::string note;             ///< free text (e.g. the command line); empty stores NULL
};

/// Inserts a `runs` row with status 'running', the code version (fmp::codeVersion()), the host
/// name, this process's id and the UTC start time; returns its id. Data rows the run writes carry
/// this id. Throws fmp::Error when `kind` is empty or `settings_json` is not valid JSON.
int64_t beginRun(Database& db, const RunInfo& info);

/// Sets `status` ("done", "failed" or "interrupted") and the UTC end time of run `run_id`.
/// Throws fmp::Error for another status, an unknown id, or a run that has already ended.
void endRun(Database& db, int64_t run_id, const std::string& status);

/// One `runs` row, as `fmp db runs` lists it.
struct RunRow {
  int64_t id{0};
  std::string kind, status, host, started_at, ended_at, code_version, note;
  std::optional<int64_t> pid;  ///< absent for runs written before schema v6
};

/// Every run, oldest first.
std::vector<RunRow> listRuns(Database& db);

/// Whether process `pid` of this host still exists (kill(pid, 0)).
bool processAlive(int64_t pid);

/// Runs left 'running' whose process is gone: on this host, with a recorded pid that no longer
/// exists. Each is set 'interrupted' with its end time and a note saying why; returns their ids.
/// Runs of other hosts, or without a pid, are left alone (nothing here can tell).
std::vector<int64_t> endStaleRuns(Database& db);

/// Every run left 'running', whatever its host, set 'interrupted' with the note `why`; returns
/// their ids. Only for a caller that knows no process writes the file (one holding its lock, as
/// the Slurm scripts do before they resume a shard).
std::vector<int64_t> endRunningRuns(Database& db, const std::string& why);

/// The current UTC time as ISO-8601 with milliseconds: "2024-05-01T12:34:56.789Z".
std::string utcNow();

/// This machine's host name (gethostname), or "unknown" if it cannot be read.
std::string hostName();

}  // namespace fmp::db
