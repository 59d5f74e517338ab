// Back-end of `fmp db merge`: copy shard databases into one dataset with remapped ids.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fmp::db {

/// What mergeShards may do beyond the safe default.
struct MergeOptions {
  /// Also merge shards that hold a `runs` row still 'running' (a job killed or still writing).
  /// Off by default: such a shard may be missing rows, or still be gaining them.
  bool include_incomplete{false};
};

/// Outcome of mergeShards. A skipped shard is an expected outcome, not an exception.
struct MergeReport {
  int shards_merged = 0;   ///< shards whose rows were copied (one committed transaction each)
  int shards_skipped = 0;  ///< shards not copied, with a reason each in `skipped_reasons`
  int shards_already_merged = 0;  ///< of `shards_skipped`, those skipped as "already merged"
  /// One line per skipped shard, starting with the shard's path.
  std::vector<std::string> skipped_reasons;
  /// Rows inserted into the output per table (runs, robots, specs, scenes, problems,
  /// trajectories, models, eval_runs, eval_results; the merge's own run row not counted).
  /// De-duplicated robots and specs count only the rows actually inserted.
  std::map<std::string, int64_t> rows_copied;
  double seconds = 0.0;  ///< wall-clock time of the whole merge, s
  int64_t run_id = 0;    ///< the output's `runs` row (kind "merge") describing this merge

  /// Sum of `rows_copied`.
  int64_t totalRows() const;
};

/// Merges fmp shard databases into `out_path` (created and migrated if needed).
///
/// Each shard is opened read-only first (Database::open, which validates the application id and
/// the schema version) and then ATTACHed read-only (`file:...?mode=ro`). Its rows are copied
/// with INSERT ... SELECT in ONE transaction per shard, so a failing shard leaves the shards
/// before it merged and itself absent. Every table is copied with new ids (shard id + the
/// output's current maximum id) and every foreign key remapped; robots are de-duplicated by
/// (urdf_hash, base_link, tip_link) and specs by hash. Copied runs keep their fields, with
/// note "merged from <shard> run <old id>" (followed by "; <old note>" when it had one).
///
/// The merge itself is a run of kind "merge" whose settings_json lists each merged shard with
/// its path, size, content hash and rows per table; the entry is written in the shard's
/// transaction. The content hash covers the shard's runs rows and each table's maximum id.
/// A shard is skipped, with a reason naming its path, when: it cannot be opened as an fmp
/// database at this build's schema version (an older shard must be migrated first with
/// `fmp db init SHARD`); it is the output file; its content hash is already recorded by any
/// merge run of the output ("already merged"; this makes merging idempotent); some of its runs
/// were already copied into the output although its hash differs (it changed since it was
/// merged, and copying it again would duplicate those rows); it holds a 'running' run and
/// `options.include_incomplete` is false; or its copy fails (the SQLite error is reported).
///
/// Throws fmp::Error when the output cannot be opened or written outside a shard's transaction,
/// or when the schema holds a table this function does not know how to merge.
MergeReport mergeShards(const std::string& out_path, const std::vector<std::string>& shard_paths,
                        const MergeOptions& options = {});

}  // namespace fmp::db
