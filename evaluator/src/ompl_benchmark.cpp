// An fmp results file written as an OMPL benchmark database (the schema Planner Arena reads).
#include "fmp/evaluator/ompl_benchmark.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include "fmp/core/error.h"
#include "fmp/db/database.h"

namespace fmp::evaluator {
namespace {

namespace fs = std::filesystem;

// The schema of ompl_benchmark_statistics.py (log format 0.2 and later), in the attached schema
// `ompl`: the writing connection is an in-memory fmp database, so an unqualified `runs` would
// name fmp's own table. Column types are the ones OMPL declares; Planner Arena picks a run
// property's plot by its declared type (BOOLEAN, ENUM, INTEGER, REAL).
constexpr const char* kOmplSchema = R"sql(
CREATE TABLE ompl.experiments (
  id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL, timelimit REAL,
  memorylimit REAL, runcount INTEGER, version VARCHAR(128), hostname VARCHAR(1024),
  cpuinfo TEXT, date DATETIME, seed VARCHAR(24), setup TEXT);
CREATE TABLE ompl.plannerConfigs (
  id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE ompl.enums (
  name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE ompl.runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
  time REAL, solved BOOLEAN, status ENUM, approximate_solution BOOLEAN, correct_solution BOOLEAN,
  solution_length REAL, solution_smoothness REAL, solution_clearance REAL,
  solution_segments INTEGER, solution_difference REAL,
  solved_strict BOOLEAN, solution_jerk REAL, self_clearance REAL, max_step REAL,
  candidates_checked INTEGER,
  FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
  FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE ompl.progress (
  runid INTEGER, time REAL, PRIMARY KEY (runid, time),
  FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
CREATE TABLE ompl.fmp_runs (
  runid INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
  result_id INTEGER NOT NULL, eval_run_id INTEGER NOT NULL, problem_id INTEGER NOT NULL,
  fmp_status TEXT NOT NULL);
CREATE VIEW ompl.bestPlannerConfigsPerExperiment AS
  WITH per_config AS (
    SELECT r.plannerid, c.name AS plannerName, r.experimentid, avg(r.solved) AS avg_solved,
           avg(r.time) AS avg_total_time
    FROM runs r JOIN plannerConfigs c ON c.id = r.plannerid
    GROUP BY r.plannerid, r.experimentid)
  SELECT plannerid, experimentid, min(avg_solved) AS avg_solved, avg_total_time
  FROM per_config GROUP BY plannerName, experimentid
  ORDER BY avg_solved DESC, avg_total_time ASC;
CREATE VIEW ompl.bestPlannerConfigs AS
  WITH per_config AS (
    SELECT r.plannerid, c.name AS plannerName, avg(r.solved) AS avg_solved,
           avg(r.time) AS avg_total_time
    FROM runs r JOIN plannerConfigs c ON c.id = r.plannerid
    GROUP BY r.plannerid)
  SELECT plannerid, min(avg_solved) AS avg_solved, avg_total_time
  FROM per_config GROUP BY plannerName
  ORDER BY avg_solved DESC, avg_total_time ASC;
)sql";

// The eval runs that go out: Table I study runs (a diversity run holds no eval_results) with at
// least one result.
constexpr const char* kExportedEvalRuns =
    "json_extract(e.settings_json, '$.study') IS NOT 'diversity' "
    "AND EXISTS (SELECT 1 FROM eval_results x WHERE x.eval_run_id = e.id)";

/// One eval run: a plannerConfigs row.
struct EvalRunInfo {
  int64_t id{0};
  std::string label, settings_json, started_at, suite_hash, code_version, host, machine;
  std::string seed;          ///< the eval seed as the settings JSON spells it
  double time_limit_s{0.0};  ///< the per-task limit every task of the run was under (0: none)
  std::string config_name;   ///< plannerConfigs.name
  int64_t config_id{0};      ///< plannerConfigs.id
};

/// One eval_results row.
struct ResultRow {
  int64_t result_id{0}, eval_run_id{0}, problem_id{0};
  std::string family, status;
  std::optional<double> time_s;
  bool success_5cm{false}, success_1cm{false};
  std::optional<double> length_rad, smoothness, jerk, clearance_m, self_clearance_m, max_step_rad,
      goal_distance_rad;
  std::optional<int64_t> waypoints, candidates_checked;
  int64_t position{std::numeric_limits<int64_t>::max()};  ///< in its suite (max: not a member)
};

/// One experiment: the rows of one family of one suite.
struct Experiment {
  std::string suite_hash, family, name;
  int64_t first_position{std::numeric_limits<int64_t>::max()};
  std::vector<const ResultRow*> rows;
};

std::optional<double> optionalDouble(const db::Statement& st, int column) {
  if (st.columnIsNull(column)) return std::nullopt;
  return st.columnDouble(column);
}

std::optional<int64_t> optionalInt(const db::Statement& st, int column) {
  if (st.columnIsNull(column)) return std::nullopt;
  return st.columnInt64(column);
}

void bindOptional(db::Statement& st, int index, const std::optional<double>& value) {
  if (value) {
    st.bind(index, *value);
  } else {
    st.bindNull(index);
  }
}

void bindOptional(db::Statement& st, int index, const std::optional<bool>& value) {
  if (value) {
    st.bind(index, *value ? 1 : 0);
  } else {
    st.bindNull(index);
  }
}

/// "Intel(R) Xeon(R) ... (2 hardware threads), Linux 6.1 x86_64" from a runs row's machine JSON.
std::string machineText(const nlohmann::json& machine) {
  if (!machine.is_object()) return "";
  std::ostringstream out;
  out << machine.value("cpu", std::string("unknown CPU"));
  if (machine.contains("hardware_threads") && machine["hardware_threads"].is_number())
    out << " (" << machine["hardware_threads"].dump() << " hardware threads)";
  if (machine.contains("os") && machine["os"].is_string())
    out << ", " << machine["os"].get<std::string>();
  return out.str();
}

nlohmann::json parseJson(const std::string& text, const std::string& path,
                         const std::string& where) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + where + ": settings_json is not JSON: " + e.what());
  }
}

std::vector<EvalRunInfo> loadEvalRuns(db::Database& db) {
  db::Statement st =
      db.prepare(std::string("SELECT e.id, e.planner, e.settings_json, e.started_at, e.suite_hash, "
                             "r.code_version, r.host, r.settings_json "
                             "FROM eval_runs e JOIN runs r ON r.id = e.run_id WHERE ") +
                 kExportedEvalRuns + " ORDER BY e.id");
  std::vector<EvalRunInfo> runs;
  while (st.step()) {
    EvalRunInfo e;
    e.id = st.columnInt64(0);
    e.label = st.columnText(1);
    e.settings_json = st.columnText(2);
    e.started_at = st.columnText(3);
    e.suite_hash = st.columnText(4);
    e.code_version = st.columnText(5);
    e.host = st.columnText(6);
    const std::string where = "eval run " + std::to_string(e.id);
    const nlohmann::json settings = parseJson(e.settings_json, db.path(), where);
    const nlohmann::json run_settings = parseJson(st.columnText(7), db.path(), where + "'s run");
    if (settings.contains("seed")) e.seed = settings["seed"].dump();
    // Every task runs under fmp eval's task timeout; an OMPL planner has its own, tighter one.
    for (const char* key : {"task_timeout_s", "time_limit_s"}) {
      if (!settings.contains(key) || !settings[key].is_number()) continue;
      const double limit_s = settings[key].get<double>();
      if (limit_s > 0.0)
        e.time_limit_s = e.time_limit_s > 0.0 ? std::min(e.time_limit_s, limit_s) : limit_s;
    }
    if (run_settings.is_object() && run_settings.contains("machine"))
      e.machine = machineText(run_settings["machine"]);
    runs.push_back(std::move(e));
  }
  return runs;
}

std::vector<ResultRow> loadResults(db::Database& db) {
  db::Statement st = db.prepare(
      std::string(
          "SELECT r.id, r.eval_run_id, r.problem_id, p.family, r.status, r.time_s, r.success_5cm, "
          "r.success_1cm, r.length_rad, r.smoothness, r.jerk, r.candidates_checked, "
          "r.min_clearance_m, r.min_self_clearance_m, r.max_step_rad, r.waypoints, "
          "r.goal_distance_rad, "
          "(SELECT min(sp.position) FROM suite_problems sp JOIN suites s ON s.id = sp.suite_id "
          " WHERE s.hash = e.suite_hash AND sp.problem_id = r.problem_id) AS position "
          "FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id "
          "JOIN problems p ON p.id = r.problem_id WHERE ") +
      kExportedEvalRuns + " ORDER BY r.eval_run_id, position, r.problem_id");
  std::vector<ResultRow> rows;
  while (st.step()) {
    ResultRow r;
    r.result_id = st.columnInt64(0);
    r.eval_run_id = st.columnInt64(1);
    r.problem_id = st.columnInt64(2);
    r.family = st.columnText(3);
    r.status = st.columnText(4);
    r.time_s = optionalDouble(st, 5);
    r.success_5cm = st.columnInt64(6) != 0;
    r.success_1cm = st.columnInt64(7) != 0;
    r.length_rad = optionalDouble(st, 8);
    r.smoothness = optionalDouble(st, 9);
    r.jerk = optionalDouble(st, 10);
    r.candidates_checked = optionalInt(st, 11);
    r.clearance_m = optionalDouble(st, 12);
    r.self_clearance_m = optionalDouble(st, 13);
    r.max_step_rad = optionalDouble(st, 14);
    r.waypoints = optionalInt(st, 15);
    r.goal_distance_rad = optionalDouble(st, 16);
    if (!st.columnIsNull(17)) r.position = st.columnInt64(17);
    rows.push_back(std::move(r));
  }
  return rows;
}

TaskStatus parseStatus(const ResultRow& r, const std::string& path) {
  for (TaskStatus s : {TaskStatus::Success, TaskStatus::NoPath, TaskStatus::Collision,
                       TaskStatus::GoalMissed, TaskStatus::Timeout, TaskStatus::Error}) {
    if (r.status == taskStatusName(s)) return s;
  }
  throw Error(path + ": eval_results row " + std::to_string(r.result_id) + ": unknown status '" +
              r.status + "'");
}

/// Experiments in suite order (by the first eval run on each suite), families in suite order.
std::vector<Experiment> groupExperiments(const std::vector<EvalRunInfo>& runs,
                                         const std::vector<ResultRow>& rows,
                                         const std::map<std::string, std::string>& suite_names) {
  std::map<int64_t, const EvalRunInfo*> run_by_id;
  std::vector<std::string> suite_order;
  for (const EvalRunInfo& e : runs) {
    run_by_id[e.id] = &e;
    if (std::find(suite_order.begin(), suite_order.end(), e.suite_hash) == suite_order.end())
      suite_order.push_back(e.suite_hash);
  }
  std::map<std::pair<std::string, std::string>, Experiment> by_key;
  for (const ResultRow& r : rows) {
    const std::string& suite = run_by_id.at(r.eval_run_id)->suite_hash;
    Experiment& x = by_key[{suite, r.family}];
    x.suite_hash = suite;
    x.family = r.family;
    x.first_position = std::min(x.first_position, r.position);
    x.rows.push_back(&r);
  }
  std::vector<Experiment> out;
  for (auto& [key, x] : by_key) out.push_back(std::move(x));
  auto suite_rank = [&](const std::string& hash) {
    return std::find(suite_order.begin(), suite_order.end(), hash) - suite_order.begin();
  };
  std::sort(out.begin(), out.end(), [&](const Experiment& a, const Experiment& b) {
    const auto ra = suite_rank(a.suite_hash), rb = suite_rank(b.suite_hash);
    if (ra != rb) return ra < rb;
    if (a.first_position != b.first_position) return a.first_position < b.first_position;
    return a.family < b.family;
  });
  const bool several_suites = suite_order.size() > 1;
  for (Experiment& x : out) {
    if (!several_suites) {
      x.name = x.family;
      continue;
    }
    const auto it = suite_names.find(x.suite_hash);
    x.name = (it != suite_names.end() ? it->second : x.suite_hash) + "/" + x.family;
  }
  return out;
}

/// Planner names as Planner Arena groups them: the label, made unique with the eval run id when
/// several eval runs share one.
void nameConfigs(std::vector<EvalRunInfo>& runs) {
  std::map<std::string, int> uses;
  for (const EvalRunInfo& e : runs) ++uses[e.label];
  for (EvalRunInfo& e : runs)
    e.config_name =
        uses[e.label] > 1 ? e.label + " (eval run " + std::to_string(e.id) + ")" : e.label;
}

std::string joinDistinct(const std::vector<std::string>& values, const std::string& sep) {
  std::vector<std::string> seen;
  for (const std::string& v : values)
    if (!v.empty() && std::find(seen.begin(), seen.end(), v) == seen.end()) seen.push_back(v);
  std::string out;
  for (const std::string& v : seen) out += (out.empty() ? "" : sep) + v;
  return out;
}

std::string setupText(const Experiment& x, const std::string& suite_name,
                      const std::string& results_path, int64_t tasks) {
  std::ostringstream out;
  out << "fmp eval of suite '" << suite_name << "' (" << x.suite_hash << "), family '" << x.family
      << "', " << tasks << " task(s) per planner, from " << results_path << ".\n"
      << "time: T, wall-clock planning time (s) from problem in to chosen path out, candidate "
         "checks included.\n"
      << "solved: fmp's SR (Bullet-verified: within 5 cm / 15 deg of the goal pose, within the "
         "joint limits, collision-free at every waypoint and segment); solved_strict: 1 cm / 15 "
         "deg.\n"
      << "status: OMPL's PlannerStatus values (fmp's outcome per run in fmp_runs.fmp_status); 10 "
         "= Invalid solution (a returned path in collision or outside the joint limits).\n"
      << "solution_length: C = sum_t |q[t+1] - q[t]| (rad); solution_smoothness: S = mean_t "
         "|q[t+1] - 2 q[t] + q[t-1]| (rad/step^2); solution_jerk: J (rad/step^3); on paths "
         "interpolated to the metric step; as stored, also for failed tasks with a path.\n"
      << "solution_clearance / self_clearance: least robot-scene / robot-self distance (m, "
         "capped at 0.1); solution_difference: joint-space distance of the path's end to the goal "
         "configuration (rad); max_step: largest per-joint step of the returned path (rad).\n";
  return out.str();
}

/// The database content, written on `db` into its attached schema `ompl`.
OmplBenchmarkExport writeBenchmark(db::Database& db, std::vector<EvalRunInfo>& runs,
                                   const std::vector<Experiment>& experiments,
                                   const std::map<std::string, std::string>& suite_names,
                                   const std::string& results_path) {
  OmplBenchmarkExport result;
  db.exec(kOmplSchema);
  {
    db::Statement st =
        db.prepare("INSERT INTO ompl.enums (name, value, description) VALUES ('status', ?1, ?2)");
    const std::vector<std::string>& names = omplStatusDescriptions();
    for (size_t i = 0; i < names.size(); ++i) {
      st.bind(1, static_cast<int64_t>(i));
      st.bind(2, names[i]);
      st.run();
    }
  }
  std::map<int64_t, EvalRunInfo*> run_by_id;
  {
    nameConfigs(runs);
    db::Statement st =
        db.prepare("INSERT INTO ompl.plannerConfigs (name, settings) VALUES (?1, ?2)");
    for (EvalRunInfo& e : runs) {
      st.bind(1, e.config_name);
      st.bind(2, e.settings_json);
      st.run();
      e.config_id = db.lastInsertId();
      run_by_id[e.id] = &e;
      ++result.planner_configs;
    }
  }
  db::Statement add_experiment = db.prepare(
      "INSERT INTO ompl.experiments (name, totaltime, timelimit, memorylimit, runcount, version, "
      "hostname, cpuinfo, date, seed, setup) VALUES (?1, ?2, ?3, 0, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  db::Statement add_run = db.prepare(
      "INSERT INTO ompl.runs (experimentid, plannerid, time, solved, status, approximate_solution, "
      "correct_solution, solution_length, solution_smoothness, solution_clearance, "
      "solution_segments, solution_difference, solved_strict, solution_jerk, self_clearance, "
      "max_step, candidates_checked) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17)");
  db::Statement add_fmp_run = db.prepare(
      "INSERT INTO ompl.fmp_runs (runid, result_id, eval_run_id, problem_id, fmp_status) "
      "VALUES (?1, ?2, ?3, ?4, ?5)");
  for (const Experiment& x : experiments) {
    double total_s = 0.0, limit_s = 0.0;
    std::map<int64_t, int64_t> runs_per_config;
    std::vector<const EvalRunInfo*> used;
    for (const ResultRow* r : x.rows) {
      const EvalRunInfo* e = run_by_id.at(r->eval_run_id);
      if (r->time_s) total_s += *r->time_s;
      if (runs_per_config[e->id]++ == 0) used.push_back(e);
    }
    std::vector<std::string> hosts, machines, seeds, versions, dates;
    for (const EvalRunInfo* e : used) {
      limit_s = std::max(limit_s, e->time_limit_s);
      hosts.push_back(e->host);
      machines.push_back(e->machine);
      seeds.push_back(e->seed);
      versions.push_back(e->code_version);
      dates.push_back(e->started_at);
    }
    int64_t run_count = 0;
    for (const auto& [id, n] : runs_per_config) run_count = std::max(run_count, n);
    const auto suite_name = suite_names.find(x.suite_hash);
    add_experiment.bind(1, x.name);
    add_experiment.bind(2, total_s);
    add_experiment.bind(3, limit_s);
    add_experiment.bind(4, run_count);
    // Planner Arena reads "<library> <version>".
    add_experiment.bind(5, "fmp " + (versions.empty() ? std::string("unknown") : versions.front()));
    add_experiment.bind(6, joinDistinct(hosts, ", "));
    add_experiment.bind(7, joinDistinct(machines, "; "));
    add_experiment.bind(8, *std::min_element(dates.begin(), dates.end()));
    add_experiment.bind(9, joinDistinct(seeds, ","));
    add_experiment.bind(
        10, setupText(x, suite_name != suite_names.end() ? suite_name->second : x.suite_hash,
                      results_path, run_count));
    add_experiment.run();
    const int64_t experiment_id = db.lastInsertId();
    result.experiments.push_back(x.name);

    for (const ResultRow* r : x.rows) {
      const TaskStatus status = parseStatus(*r, results_path);
      // OMPL's two verdicts on a returned path, where fmp's status settles them: a valid path
      // reaches the goal or stops short; a collision row does not say whether it reached it.
      std::optional<bool> approximate, correct;
      if (status == TaskStatus::Success || status == TaskStatus::GoalMissed) {
        approximate = status == TaskStatus::GoalMissed;
        correct = true;
      } else if (status == TaskStatus::Collision) {
        correct = false;
      }
      add_run.bind(1, experiment_id);
      add_run.bind(2, run_by_id.at(r->eval_run_id)->config_id);
      bindOptional(add_run, 3, r->time_s);
      add_run.bind(4, r->success_5cm ? 1 : 0);
      add_run.bind(5, omplStatusValue(status));
      bindOptional(add_run, 6, approximate);
      bindOptional(add_run, 7, correct);
      bindOptional(add_run, 8, r->length_rad);
      bindOptional(add_run, 9, r->smoothness);
      bindOptional(add_run, 10, r->clearance_m);
      if (r->waypoints) {
        add_run.bind(11, std::max<int64_t>(0, *r->waypoints - 1));
      } else {
        add_run.bindNull(11);
      }
      bindOptional(add_run, 12, r->goal_distance_rad);
      add_run.bind(13, r->success_1cm ? 1 : 0);
      bindOptional(add_run, 14, r->jerk);
      bindOptional(add_run, 15, r->self_clearance_m);
      bindOptional(add_run, 16, r->max_step_rad);
      add_run.bind(17, r->candidates_checked);
      add_run.run();
      const int64_t run_id = db.lastInsertId();
      add_fmp_run.bind(1, run_id);
      add_fmp_run.bind(2, r->result_id);
      add_fmp_run.bind(3, r->eval_run_id);
      add_fmp_run.bind(4, r->problem_id);
      add_fmp_run.bind(5, r->status);
      add_fmp_run.run();
      ++result.runs;
    }
  }
  return result;
}

void removeQuietly(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

}  // namespace

const std::vector<std::string>& omplStatusDescriptions() {
  static const std::vector<std::string> kNames = {
      "Unknown status", "Invalid start",        "Invalid goal",    "Unrecognized goal type",
      "Timeout",        "Approximate solution", "Exact solution",  "Crash",
      "Abort",          "Infeasible",           "Invalid solution"};
  return kNames;
}

int omplStatusValue(TaskStatus status) {
  switch (status) {
    case TaskStatus::Success:
      return 6;  // EXACT_SOLUTION
    case TaskStatus::GoalMissed:
      return 5;  // APPROXIMATE_SOLUTION: a valid path that stops short of the goal
    case TaskStatus::Timeout:
      return 4;  // TIMEOUT
    case TaskStatus::NoPath:
      return 8;  // ABORT: no solution, for another reason than the time limit
    case TaskStatus::Error:
      return 7;  // CRASH
    case TaskStatus::Collision:
      return 10;  // fmp's own: the path returned is invalid
  }
  return 0;  // UNKNOWN
}

OmplBenchmarkExport exportOmplBenchmark(const OmplBenchmarkSettings& settings) {
  if (settings.results_path.empty()) throw Error("fmp export ompl-benchmark: no --results given");
  if (settings.out_path.empty()) throw Error("fmp export ompl-benchmark: no --out given");
  const fs::path out(settings.out_path);
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (fs::equivalent(out, settings.results_path, ec))
      throw Error(settings.out_path + ": is the results file itself; give another --out");
    if (!settings.overwrite)
      throw Error(settings.out_path + ": already exists (give --force to replace it)");
    if (fs::is_directory(out, ec)) throw Error(settings.out_path + ": is a directory");
  }
  const fs::path out_dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(out_dir, ec))
    throw Error(settings.out_path + ": no such directory " + out_dir.string());

  // 1. Read everything first: a results file that cannot be exported costs no output file.
  std::vector<EvalRunInfo> runs;
  std::vector<ResultRow> rows;
  std::map<std::string, std::string> suite_names;
  {
    db::Database results = db::Database::open(settings.results_path, db::OpenMode::ReadOnly);
    runs = loadEvalRuns(results);
    if (runs.empty()) {
      throw Error(settings.results_path +
                  ": no eval results to export (no eval run with an eval_results row; fmp eval "
                  "--results writes them)");
    }
    rows = loadResults(results);
    db::Statement st = results.prepare("SELECT hash, name FROM suites ORDER BY id");
    while (st.step()) suite_names.emplace(st.columnText(0), st.columnText(1));
  }
  for (const ResultRow& r : rows) parseStatus(r, settings.results_path);
  const std::vector<Experiment> experiments = groupExperiments(runs, rows, suite_names);

  // 2. Write under a temporary name beside the output, then rename: a failure leaves nothing.
  const fs::path partial =
      out.parent_path() / (out.filename().string() + ".partial-" + std::to_string(::getpid()));
  const fs::path journal(partial.string() + "-journal");
  removeQuietly(partial);
  OmplBenchmarkExport result;
  try {
    // fmp's wrapper opens only fmp databases; the benchmark file is attached to an in-memory
    // one and written there, every table qualified with `ompl.`.
    db::Database writer = db::Database::open(":memory:");
    db::Statement attach = writer.prepare("ATTACH DATABASE ?1 AS ompl");
    attach.bind(1, partial.string());
    attach.run();
    {
      db::Transaction tx(writer);
      result = writeBenchmark(writer, runs, experiments, suite_names, settings.results_path);
      tx.commit();
    }
    writer.exec("DETACH DATABASE ompl");
  } catch (const std::exception& e) {
    removeQuietly(partial);
    removeQuietly(journal);
    throw Error(settings.out_path + ": cannot write the benchmark database (" + e.what() + ")");
  }
  if (!settings.overwrite && fs::exists(out, ec)) {
    removeQuietly(partial);
    throw Error(settings.out_path + ": appeared while it was written (give --force to replace it)");
  }
  fs::rename(partial, out, ec);
  if (ec) {
    removeQuietly(partial);
    throw Error(settings.out_path + ": cannot rename " + partial.string() +
                " to it: " + ec.message());
  }
  result.out_path = settings.out_path;
  return result;
}

}  // namespace fmp::evaluator
