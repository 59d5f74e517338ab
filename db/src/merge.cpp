// mergeShards: copies shard databases into one output with INSERT ... SELECT and remapped ids.
#include "fmp/db/merge.h"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>
#include <utility>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "sql_text.h"

namespace fmp::db {
namespace {

// Name of the attached shard inside the output's connection (also in ShardAttachment::detach).
constexpr const char* kShard = "fmp_shard";

// How each table is merged, in an order where every parent precedes its children. A table
// with a key is de-duplicated on it (its rows map onto an existing output row with the same
// key); every other table is copied whole with ids shifted past the output's maximum id.
struct TablePlan {
  const char* name;
  std::vector<const char*> dedup_key;
};

const std::vector<TablePlan>& tablePlans() {
  static const std::vector<TablePlan> kPlans = {
      {"runs", {}},           {"robots", {"urdf_hash", "base_link", "tip_link"}},
      {"specs", {"hash"}},    {"scenes", {}},
      {"models", {}},         {"problems", {}},
      {"trajectories", {}},   {"suites", {}},
      {"suite_problems", {}}, {"eval_runs", {}},
      {"eval_results", {}},   {"diversity_results", {}},
  };
  return kPlans;
}

struct ForeignKey {
  std::string column;
  std::string parent;
};

// A table as the output's schema has it: columns from PRAGMA table_info, foreign keys from
// PRAGMA foreign_key_list, so a migration that adds a column is merged without code changes.
struct TableShape {
  std::string name;
  std::vector<std::string> columns;
  std::vector<ForeignKey> foreign_keys;
  std::vector<std::string> dedup_key;
};

using internal::quoteIdentifier;

std::string mapTable(const std::string& table) { return "fmp_merge_map_" + table; }

bool startsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// Reads the shape of every table and checks the plan covers the schema exactly: a migration
// that adds a table must also teach the merge how to copy it.
std::vector<TableShape> readShapes(Database& out) {
  std::vector<TableShape> shapes;
  std::vector<std::string> known;
  for (const TablePlan& plan : tablePlans()) {
    TableShape shape;
    shape.name = plan.name;
    for (const char* key : plan.dedup_key) shape.dedup_key.emplace_back(key);

    Statement columns =
        out.prepare("SELECT name, pk FROM pragma_table_info(?1, 'main') ORDER BY cid");
    columns.bind(1, shape.name);
    bool has_id = false;
    while (columns.step()) {
      const std::string column = columns.columnText(0);
      if (columns.columnInt64(1) != 0 && column == "id") has_id = true;
      shape.columns.push_back(column);
    }
    if (shape.columns.empty()) {
      throw Error(out.path() + ": merge: table '" + shape.name + "' is missing from the schema");
    }
    if (!has_id) {
      throw Error(out.path() + ": merge: table '" + shape.name +
                  "' has no 'id' primary key column, which the merge remaps");
    }

    Statement keys =
        out.prepare("SELECT \"from\", \"table\", \"to\" FROM pragma_foreign_key_list(?1, 'main')");
    keys.bind(1, shape.name);
    while (keys.step()) {
      ForeignKey key{keys.columnText(0), keys.columnText(1)};
      const std::string to = keys.columnText(2);
      const bool parent_known = std::find(known.begin(), known.end(), key.parent) != known.end();
      if (!parent_known || (!to.empty() && to != "id")) {
        throw Error(out.path() + ": merge: foreign key " + shape.name + "." + key.column + " -> " +
                    key.parent + "(" + to +
                    ") is not one the merge can remap (parent must be an earlier table's id)");
      }
      shape.foreign_keys.push_back(std::move(key));
    }
    known.push_back(shape.name);
    shapes.push_back(std::move(shape));
  }

  Statement tables = out.prepare(
      "SELECT name FROM main.sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' "
      "ORDER BY name");
  while (tables.step()) {
    const std::string name = tables.columnText(0);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      throw Error(out.path() + ": merge: table '" + name +
                  "' is not known to the merge (db/src/merge.cpp tablePlans); refusing to drop "
                  "its rows");
    }
  }
  return shapes;
}

int64_t queryInt(Database& db, const std::string& sql) {
  Statement statement = db.prepare(sql);
  if (!statement.step()) throw Error(db.path() + ": no row from " + sql);
  return statement.columnInt64(0);
}

// Percent-encodes the characters that SQLite's URI parser would otherwise interpret.
std::string fileUri(const std::string& absolute_path) {
  std::string uri = "file://";
  for (char c : absolute_path) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '%' || c == '?' || c == '#' || byte < 0x21 || byte >= 0x7F) {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned>(byte));
      uri += buf;
    } else {
      uri += c;
    }
  }
  return uri + "?mode=ro";
}

// ATTACHes a shard read-only for the guard's lifetime. Declared before the Transaction that
// uses it, so the transaction has ended (DETACH is refused inside one) when it detaches.
class ShardAttachment {
 public:
  ShardAttachment(Database& out, const std::string& absolute_path) : out_(out) {
    Statement attach = out_.prepare(std::string("ATTACH DATABASE ?1 AS ") + kShard);
    attach.bind(1, fileUri(absolute_path));
    attach.run();
    attached_ = true;
    // Without URI support SQLite would have attached (and created) a file literally named
    // "file://...", writable; refuse that rather than risk writing to a shard.
    if (sqlite3_db_readonly(out_.nativeHandle(), kShard) != 1) {
      detach();  // the destructor does not run when the constructor throws
      throw Error(absolute_path +
                  ": could not be attached read-only (is this SQLite built without URI "
                  "filenames?)");
    }
  }
  ShardAttachment(const ShardAttachment&) = delete;
  ShardAttachment& operator=(const ShardAttachment&) = delete;
  ~ShardAttachment() { detach(); }

 private:
  void detach() noexcept {
    if (!attached_) return;
    attached_ = false;
    sqlite3_exec(out_.nativeHandle(), "DETACH DATABASE fmp_shard", nullptr, nullptr, nullptr);
  }

  Database& out_;
  bool attached_ = false;
};

// Identifies a shard's contents cheaply: its runs rows (every data row names one) and each
// table's maximum id (rows appended by a still-running job change it).
std::string shardContentHash(Database& out, const std::vector<TableShape>& shapes) {
  const std::string shard = kShard;
  std::string text = [&] {
    Statement runs = out.prepare(
        "SELECT coalesce(group_concat(r, char(10)), '') FROM (SELECT json_array(id, kind, "
        "code_version, seed, settings_json, host, started_at, ended_at, status, note) AS r FROM " +
        shard + ".runs ORDER BY id)");
    runs.step();
    return runs.columnText(0);
  }();
  for (const TableShape& shape : shapes) {
    text += "\n" + shape.name + ":" +
            std::to_string(queryInt(out, "SELECT coalesce(max(id), 0) FROM " + shard + "." +
                                             quoteIdentifier(shape.name)));
  }
  return contentHash(text);
}

// SELECT expression giving the output value of `column` of a `shape` row aliased `s`.
std::string columnExpression(const TableShape& shape, const std::string& column,
                             const std::map<std::string, int64_t>& offsets,
                             const std::map<std::string, bool>& deduplicated) {
  const std::string source = "s." + quoteIdentifier(column);
  if (column == "id") return source + " + " + std::to_string(offsets.at(shape.name));
  for (const ForeignKey& key : shape.foreign_keys) {
    if (key.column != column) continue;
    if (deduplicated.at(key.parent)) {
      return "(SELECT m.new FROM temp." + mapTable(key.parent) + " AS m WHERE m.old = " + source +
             ")";
    }
    return source + " + " + std::to_string(offsets.at(key.parent));  // NULL stays NULL
  }
  if (shape.name == "runs" && column == "note") {
    return "'merged from ' || ?1 || ' run ' || s.id || coalesce('; ' || s.note, '')";
  }
  return source;
}

std::string keyMatch(const std::vector<std::string>& key, const std::string& a,
                     const std::string& b) {
  std::string sql;
  for (const std::string& column : key) {
    if (!sql.empty()) sql += " AND ";
    sql += a + "." + quoteIdentifier(column) + " = " + b + "." + quoteIdentifier(column);
  }
  return sql;
}

// Copies one table of the attached shard into main; returns the rows inserted.
int64_t copyTable(Database& out, const TableShape& shape, const std::string& shard_label,
                  const std::map<std::string, int64_t>& offsets,
                  const std::map<std::string, bool>& deduplicated) {
  const std::string shard_table = std::string(kShard) + "." + quoteIdentifier(shape.name);
  const std::string main_table = "main." + quoteIdentifier(shape.name);
  std::string columns;
  std::string values;
  for (const std::string& column : shape.columns) {
    if (!columns.empty()) {
      columns += ", ";
      values += ", ";
    }
    columns += quoteIdentifier(column);
    values += columnExpression(shape, column, offsets, deduplicated);
  }
  std::string sql = "INSERT INTO " + main_table + " (" + columns + ") SELECT " + values + " FROM " +
                    shard_table + " AS s";
  if (!shape.dedup_key.empty()) {
    // One representative per key, and only for keys the output does not hold yet.
    sql += " WHERE s.id = (SELECT min(k.id) FROM " + shard_table + " AS k WHERE " +
           keyMatch(shape.dedup_key, "k", "s") + ") AND NOT EXISTS (SELECT 1 FROM " + main_table +
           " AS o WHERE " + keyMatch(shape.dedup_key, "o", "s") + ")";
  }
  sql += " ORDER BY s.id";
  Statement insert = out.prepare(sql);
  if (shape.name == "runs") insert.bind(1, shard_label);
  insert.run();
  const int64_t inserted = out.changes();

  if (!shape.dedup_key.empty()) {
    const std::string map = "temp." + mapTable(shape.name);
    out.exec("CREATE TEMP TABLE " + mapTable(shape.name) +
             " (old INTEGER PRIMARY KEY, new INTEGER NOT NULL)");
    out.exec("INSERT INTO " + map + " (old, new) SELECT s.id, (SELECT min(o.id) FROM " +
             main_table + " AS o WHERE " + keyMatch(shape.dedup_key, "o", "s") + ") FROM " +
             shard_table + " AS s");
  }
  return inserted;
}

struct ShardResult {
  bool merged = false;
  bool already_merged = false;
  std::string reason;  // why it was skipped, when not merged
  nlohmann::json entry;
};

ShardResult skip(std::string reason, bool already_merged = false) {
  ShardResult result;
  result.reason = std::move(reason);
  result.already_merged = already_merged;
  return result;
}

ShardResult mergeOne(Database& out, const std::vector<TableShape>& shapes,
                     const std::string& shard_path, const MergeOptions& options,
                     int64_t merge_run_id, std::map<std::string, int64_t>& rows_copied) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string absolute = fs::absolute(shard_path, ec).lexically_normal().string();
  if (fs::exists(shard_path, ec) && fs::equivalent(shard_path, out.path(), ec)) {
    return skip(shard_path + ": is the merge output itself");
  }
  // Identifies the file (application id, schema version) before anything attaches it.
  { Database::open(shard_path, OpenMode::ReadOnly); }

  ShardAttachment attachment(out, absolute);
  Transaction transaction(out);
  const std::string shard = kShard;

  const std::string hash = shardContentHash(out, shapes);
  {
    // Any merge run counts, even one left 'running' by a killed merge: a shard's entry is
    // written in the same transaction as its rows.
    Statement recorded = out.prepare(
        "SELECT r.id FROM main.runs AS r, json_each(r.settings_json, '$.shards') AS j "
        "WHERE r.kind = 'merge' AND json_extract(j.value, '$.content_hash') = ?1 "
        "ORDER BY r.id LIMIT 1");
    recorded.bind(1, hash);
    if (recorded.step()) {
      return skip(shard_path + ": already merged (content hash " + hash +
                      " recorded by merge run " + std::to_string(recorded.columnInt64(0)) + " of " +
                      out.path() + ")",
                  true);
    }
  }
  {
    // Same run (all but its status, end time and note) already in the output: the shard grew
    // or finished since it was merged; copying it again would duplicate the earlier rows.
    Statement overlap = out.prepare(
        "SELECT s.id, o.id FROM " + shard +
        ".runs AS s JOIN main.runs AS o ON o.kind = s.kind "
        "AND o.started_at = s.started_at AND o.code_version = s.code_version AND o.seed IS s.seed "
        "AND o.host IS s.host AND o.settings_json = s.settings_json ORDER BY s.id LIMIT 1");
    if (overlap.step()) {
      return skip(shard_path + ": its run " + std::to_string(overlap.columnInt64(0)) +
                  " is already in " + out.path() + " as run " +
                  std::to_string(overlap.columnInt64(1)) +
                  " but the shard changed since (content hash " + hash +
                  " is new); merging it again would duplicate rows, merge into a new output");
    }
  }
  std::string running;
  {
    Statement incomplete =
        out.prepare("SELECT id, kind FROM " + shard + ".runs WHERE status = 'running' ORDER BY id");
    while (incomplete.step()) {
      if (!running.empty()) running += ", ";
      running += std::to_string(incomplete.columnInt64(0)) + " (" + incomplete.columnText(1) + ")";
    }
  }
  if (!running.empty() && !options.include_incomplete) {
    return skip(shard_path + ": incomplete: runs.status is 'running' for run " + running +
                " (a job was killed or is still writing); resume it, or merge anyway with "
                "--include-incomplete");
  }

  std::map<std::string, int64_t> offsets;
  std::map<std::string, bool> deduplicated;
  for (const TableShape& shape : shapes) {
    offsets[shape.name] =
        queryInt(out, "SELECT coalesce(max(id), 0) FROM main." + quoteIdentifier(shape.name));
    deduplicated[shape.name] = !shape.dedup_key.empty();
  }
  nlohmann::json rows = nlohmann::json::object();
  std::map<std::string, int64_t> copied;
  for (const TableShape& shape : shapes) {
    copied[shape.name] = copyTable(out, shape, absolute, offsets, deduplicated);
    rows[shape.name] = copied[shape.name];
  }
  for (const TableShape& shape : shapes) {
    if (!shape.dedup_key.empty()) out.exec("DROP TABLE temp." + mapTable(shape.name));
  }

  ShardResult result;
  result.merged = true;
  result.entry = {{"path", absolute},
                  {"bytes", static_cast<int64_t>(fs::file_size(shard_path, ec))},
                  {"content_hash", hash},
                  {"source_runs", queryInt(out, "SELECT count(*) FROM " + shard + ".runs")},
                  {"incomplete", !running.empty()},
                  {"rows", rows}};
  Statement record = out.prepare(
      "UPDATE runs SET settings_json = json_insert(settings_json, '$.shards[#]', json(?1)) "
      "WHERE id = ?2");
  record.bind(1, result.entry.dump());
  record.bind(2, merge_run_id);
  record.run();
  transaction.commit();
  for (const auto& [table, count] : copied) rows_copied[table] += count;
  return result;
}

}  // namespace

int64_t MergeReport::totalRows() const {
  int64_t total = 0;
  for (const auto& entry : rows_copied) total += entry.second;
  return total;
}

MergeReport mergeShards(const std::string& out_path, const std::vector<std::string>& shard_paths,
                        const MergeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  MergeReport report;
  Database out = Database::open(out_path, OpenMode::ReadWrite);
  const std::vector<TableShape> shapes = readShapes(out);
  for (const TableShape& shape : shapes) report.rows_copied[shape.name] = 0;

  const nlohmann::json settings = {{"output", out_path},
                                   {"include_incomplete", options.include_incomplete},
                                   {"shards_requested", shard_paths},
                                   {"shards", nlohmann::json::array()},
                                   {"skipped", nlohmann::json::array()}};
  report.run_id = beginRun(out, {"merge", std::nullopt, settings.dump(),
                                 "fmp db merge of " + std::to_string(shard_paths.size()) +
                                     " shard(s) into " + out_path});
  try {
    nlohmann::json skipped = nlohmann::json::array();
    for (const std::string& path : shard_paths) {
      ShardResult result;
      try {
        result = mergeOne(out, shapes, path, options, report.run_id, report.rows_copied);
      } catch (const Error& e) {
        const std::string message = e.what();
        result = skip(startsWith(message, path) ? message : path + ": " + message);
      }
      if (result.merged) {
        ++report.shards_merged;
        continue;
      }
      ++report.shards_skipped;
      if (result.already_merged) ++report.shards_already_merged;
      report.skipped_reasons.push_back(result.reason);
      skipped.push_back({{"path", path}, {"reason", result.reason}});
    }
    Statement record = out.prepare(
        "UPDATE runs SET settings_json = json_set(settings_json, '$.skipped', json(?1)) "
        "WHERE id = ?2");
    record.bind(1, skipped.dump());
    record.bind(2, report.run_id);
    record.run();
    endRun(out, report.run_id, "done");
  } catch (...) {
    try {
      endRun(out, report.run_id, "failed");
    } catch (const Error&) {
      // The original error says more than a failure to record it.
    }
    throw;
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace fmp::db
