// `fmp db init|info|query|check|merge|stats`: create, inspect, query and merge fmp databases.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/db/database.h"
#include "fmp/db/inspect.h"
#include "fmp/db/merge.h"
#include "fmp/db/provenance.h"
#include "fmp/db/schema.h"
#include "fmp/db/stats.h"

namespace fmp::cli {

void addDbCommands(CLI::App& app, Action& action) {
  CLI::App* db = app.add_subcommand("db", "Create, inspect, query and check fmp SQLite databases");
  db->require_subcommand(1);
  auto path = std::make_shared<std::string>();

  CLI::App* init =
      db->add_subcommand("init", "Create a database (or migrate an older one) at PATH");
  init->add_option("PATH", *path, "Database file")->required();
  init->callback([&action, path] {
    action = [path] {
      db::Database d = db::Database::open(*path, db::OpenMode::ReadWrite);
      std::cout << *path << ": fmp database, schema version " << d.schemaVersion() << "\n";
      return 0;
    };
  });

  CLI::App* info = db->add_subcommand("info", "Schema version, size and row counts per table");
  info->add_option("PATH", *path, "Database file")->required()->check(CLI::ExistingFile);
  info->callback([&action, path] {
    action = [path] {
      db::Database d = db::Database::open(*path, db::OpenMode::ReadOnly);
      const db::DbInfo i = db::describe(d);
      std::cout << i.path << ": schema version " << i.schema_version << ", journal "
                << i.journal_mode << ", " << i.page_count * i.page_size / 1024 << " KiB\n";
      for (const db::TableCount& t : i.tables)
        std::cout << "  " << t.table << ": " << t.rows << " rows\n";
      return 0;
    };
  });

  auto sql = std::make_shared<std::string>();
  auto csv = std::make_shared<bool>(false);
  auto json = std::make_shared<bool>(false);
  CLI::App* query =
      db->add_subcommand("query", "Run SQL on a read-only connection and print the rows");
  query->add_option("PATH", *path, "Database file")->required()->check(CLI::ExistingFile);
  query->add_option("SQL", *sql, "SQL statement")->required();
  auto format_name = std::make_shared<std::string>("table");
  auto out_path = std::make_shared<std::string>();
  auto raw = std::make_shared<bool>(false);
  auto* format_opt =
      query
          ->add_option("--format", *format_name,
                       "table, csv (RFC 4180), json (array of objects) or markdown (a pipe table)")
          ->check(CLI::IsMember({"table", "csv", "json", "markdown"}))
          ->capture_default_str();
  auto* csv_flag = query->add_flag("--csv", *csv, "Same as --format csv")->excludes(format_opt);
  query->add_flag("--json", *json, "Same as --format json")
      ->excludes(csv_flag)
      ->excludes(format_opt);
  query->add_option("--out", *out_path, "Write the rows to this file instead of standard output");
  query->add_flag("--raw", *raw,
                  "Blobs as their byte counts, also where a <column>_shape gives their array");
  query->callback([&action, path, sql, csv, json, format_name, out_path, raw] {
    action = [=] {
      db::Database d = db::Database::open(*path, db::OpenMode::ReadOnly);
      const db::QueryFormat format = *csv    ? db::QueryFormat::Csv
                                     : *json ? db::QueryFormat::Json
                                             : db::parseQueryFormat(*format_name);
      if (out_path->empty()) {
        db::runQuery(d, *sql, format, std::cout, *raw);
        return 0;
      }
      // Written beside the target and renamed: a failed query leaves no half file.
      const std::string tmp = *out_path + ".tmp";
      {
        std::ofstream file(tmp, std::ios::trunc);
        if (!file) throw fmp::Error(*out_path + ": cannot write (--out)");
        try {
          db::runQuery(d, *sql, format, file, *raw);
        } catch (...) {
          file.close();
          std::remove(tmp.c_str());
          throw;
        }
        if (!file.flush()) throw fmp::Error(*out_path + ": write failed (--out)");
      }
      std::filesystem::rename(tmp, *out_path);
      return 0;
    };
  });

  CLI::App* check = db->add_subcommand("check", "Integrity and foreign-key check");
  check->add_option("PATH", *path, "Database file")->required()->check(CLI::ExistingFile);
  check->callback([&action, path] {
    action = [path] {
      db::Database d = db::Database::open(*path, db::OpenMode::ReadOnly);
      const db::CheckReport r = db::check(d);
      for (const std::string& p : r.problems) std::cout << "  " << p << "\n";
      std::cout << *path << ": "
                << (r.ok ? "ok" : std::to_string(r.problems.size()) + " problem(s)") << "\n";
      return r.ok ? 0 : 1;
    };
  });

  auto out = std::make_shared<std::string>();
  auto shards = std::make_shared<std::vector<std::string>>();
  auto merge_options = std::make_shared<db::MergeOptions>();
  CLI::App* merge = db->add_subcommand(
      "merge", "Copy shards into OUT with new ids (idempotent; one transaction per shard)");
  merge->add_option("OUT", *out, "Output database (created if missing)")->required();
  merge->add_option("SHARD", *shards, "Shard databases to merge")->required();
  merge->add_flag("--include-incomplete", merge_options->include_incomplete,
                  "Also merge shards with a run still 'running' (killed or unfinished jobs)");
  merge->callback([&action, out, shards, merge_options] {
    action = [=] {
      const db::MergeReport r = db::mergeShards(*out, *shards, *merge_options);
      for (const auto& [table, rows] : r.rows_copied)
        std::cout << "  " << table << ": " << rows << " rows\n";
      for (const std::string& reason : r.skipped_reasons)
        std::cout << "  skipped " << reason << "\n";
      const int64_t total = r.totalRows();
      std::cout << *out << ": merged " << r.shards_merged << " shard(s), skipped "
                << r.shards_skipped << " (" << r.shards_already_merged << " already merged); "
                << total << " rows in " << r.seconds << " s ("
                << static_cast<int64_t>(r.seconds > 0.0 ? static_cast<double>(total) / r.seconds
                                                        : 0.0)
                << " rows/s), merge run " << r.run_id << "\n";
      // A shard skipped for any reason but "already merged" needs the user's attention.
      return r.shards_skipped > r.shards_already_merged ? 1 : 0;
    };
  });

  CLI::App* runs = db->add_subcommand("runs",
                                      "List the runs (stage, status, host, process, times); end "
                                      "those left running by a dead process");
  auto runs_path = std::make_shared<std::string>();
  runs->add_option("PATH", *runs_path, "Database file")->required()->check(CLI::ExistingFile);
  auto end_stale = std::make_shared<bool>(false);
  auto runs_json = std::make_shared<bool>(false);
  runs->add_flag(
      "--end-stale", *end_stale,
      "Mark 'interrupted' the runs left 'running' by a process of this host that no longer exists "
      "(runs of other hosts are left alone)");
  auto end_running = std::make_shared<std::string>();
  runs->add_option("--end-running", *end_running,
                   "Mark 'interrupted' every run left 'running', on any host, noting this reason; "
                   "only when nothing "
                   "writes the file (e.g. while holding its lock, as scripts/slurm does)")
      ->excludes("--end-stale");
  runs->add_flag("--json", *runs_json, "JSON output");
  runs->callback([&action, runs_path, end_stale, runs_json, end_running] {
    action = [=] {
      std::vector<int64_t> ended;
      if (!end_running->empty()) {
        db::Database d = db::Database::open(*runs_path);
        ended = db::endRunningRuns(d, *end_running);
        spdlog::info("{}: {} running run(s) marked interrupted", *runs_path, ended.size());
      }
      if (*end_stale) {
        db::Database d = db::Database::open(*runs_path);
        ended = db::endStaleRuns(d);
        spdlog::info("{}: {} stale run(s) marked interrupted", *runs_path, ended.size());
      }
      db::Database d = db::Database::open(*runs_path, db::OpenMode::ReadOnly);
      const std::vector<db::RunRow> rows = db::listRuns(d);
      if (*runs_json) {
        nlohmann::json j = nlohmann::json::array();
        for (const db::RunRow& r : rows) {
          j.push_back({{"id", r.id},
                       {"kind", r.kind},
                       {"status", r.status},
                       {"host", r.host},
                       {"pid", r.pid ? nlohmann::json(*r.pid) : nlohmann::json(nullptr)},
                       {"started_at", r.started_at},
                       {"ended_at", r.ended_at},
                       {"code_version", r.code_version},
                       {"note", r.note}});
        }
        std::cout << j.dump(2) << "\n";
        return 0;
      }
      std::cout << "id\tkind\tstatus\thost\tpid\tstarted_at\tended_at\tcode_version\n";
      for (const db::RunRow& r : rows) {
        std::cout << r.id << "\t" << r.kind << "\t" << r.status << "\t" << r.host << "\t"
                  << (r.pid ? std::to_string(*r.pid) : "-") << "\t" << r.started_at << "\t"
                  << (r.ended_at.empty() ? "-" : r.ended_at) << "\t" << r.code_version << "\n";
      }
      return 0;
    };
  });

  CLI::App* stats =
      db->add_subcommand("stats", "Counts by family/split/planner/status and metric distributions");
  stats->add_option("PATH", *path, "Database file")->required()->check(CLI::ExistingFile);
  auto stats_json = std::make_shared<bool>(false);
  stats->add_flag("--json", *stats_json, "JSON output");
  stats->callback([&action, path, stats_json] {
    action = [=] {
      db::Database d = db::Database::open(*path, db::OpenMode::ReadOnly);
      const db::DatasetStats st = db::computeStats(d);
      if (*stats_json) {
        std::cout << db::statsToJson(st).dump(2) << "\n";
      } else {
        db::printStats(st, std::cout);
      }
      return 0;
    };
  });
}

}  // namespace fmp::cli
