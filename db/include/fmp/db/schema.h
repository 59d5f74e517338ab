// The fmp database schema: its version, application id and ordered migrations.
#pragma once

#include <cstdint>
#include <vector>

namespace fmp::db {

class Database;

/// Schema version this build writes and reads (`PRAGMA user_version`).
constexpr int kSchemaVersion = 9;

/// `PRAGMA application_id` of every fmp database: "FMP1" in ASCII.
constexpr int32_t kApplicationId = 0x464D5031;

/// One step of the schema: the SQL that takes a database from `version - 1` to `version`.
struct Migration {
  int version;      ///< the user_version after this step; 1, 2, 3, ... without gaps
  const char* sql;  ///< one or more statements; must not BEGIN/COMMIT itself
};

/// The built-in migrations, in order; the last one's version is kSchemaVersion.
const std::vector<Migration>& migrations();

/// Brings `db` to kSchemaVersion with the built-in migrations (see the overload).
void migrate(Database& db);

/// Applies every migration in `steps` whose version is above the file's `PRAGMA user_version`,
/// all in ONE transaction (BEGIN IMMEDIATE) that also sets user_version and application_id:
/// a failure leaves the database at its old version. The version is re-read inside the
/// transaction, so two processes opening a new file at once migrate it once.
/// Throws fmp::Error when `steps` is not numbered 1..N without gaps, when the file's version is
/// above N, when `db` is read-only and behind, or when a step's SQL fails (naming the step).
void migrate(Database& db, const std::vector<Migration>& steps);

}  // namespace fmp::db
