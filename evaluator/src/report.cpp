// The Markdown report: header (machine, suite, model, seeds, metrics), Table I blocks, studies.
#include "fmp/evaluator/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "failure_report.h"
#include "fmp/core/error.h"
#include "fmp/core/version.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "fmp/evaluator/suite.h"
#include "fmp/evaluator/view.h"
#include "fmp/policy/train.h"

namespace fmp::evaluator {
namespace {

using Row = std::vector<std::optional<std::string>>;

std::vector<Row> query(db::Database& db, const std::string& sql) {
  db::Statement st = db.prepare(sql);
  std::vector<Row> rows;
  while (st.step()) {
    Row r;
    for (int c = 0; c < st.columnCount(); ++c) {
      if (st.columnIsNull(c)) {
        r.push_back(std::nullopt);
      } else {
        r.push_back(st.columnText(c));
      }
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

double num(const std::optional<std::string>& v) { return v ? std::stod(*v) : std::nan(""); }

struct Column {
  int64_t eval_run_id;
  std::string label;
  std::string kind;
  int candidates{0};
  int flow_steps{0};
  int denoise_steps{0};
  std::string family;  ///< learned policies: fmp, dmp, gmm, det
  std::string selection;
  bool plain{true};  ///< fmp without guidance or repair (the N and flow-step sweeps)
  nlohmann::json settings;
  int64_t model_id{0};     ///< 0: none
  std::string head, arch;  ///< the model's head and network (ModelConfig)
  int64_t parameters{0};
  int diffusion_steps{0};  ///< the diffusion model's DDPM steps
  /// A policy run at its sampler's default steps (flow 20, the diffusion model's DDPM steps).
  bool defaultSteps() const {
    if (kind != "fmp") return true;
    if (family == "dmp") return denoise_steps == 0 || denoise_steps == diffusion_steps;
    return family != "fmp" || flow_steps == 20;
  }
};

/// One cell: n, mean, std (population, sqrt of avg(x²) − avg(x)²).
struct Cell {
  int n{0};
  double mean{0}, std{0};
};

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

/// Family order of Table I, then any other family alphabetically, then "all".
std::vector<std::string> familyOrder(const std::set<std::string>& present) {
  std::vector<std::string> out;
  for (const std::string& f : heldoutFamilies()) {
    if (present.count(f)) out.push_back(f);
  }
  for (const std::string& f : present) {
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  }
  return out;
}

std::string joinIds(const std::vector<Column>& cols) {
  std::string s;
  for (const Column& c : cols) s += (s.empty() ? "" : ", ") + std::to_string(c.eval_run_id);
  return s;
}

struct Metric {
  const char* title;   // block heading
  const char* column;  // v_table1 columns <column>_n, <column>_mean (or _pct) and <column>_std
  bool higher_better;
  int digits;
  bool percent;  // mean only, already in %
};

const std::vector<Metric>& metricBlocks() {
  static const std::vector<Metric> kBlocks = {
      {"T (s) ↓", "t", false, 3, false},
      {"SR (%) ↑ — 5 cm / 15°", "sr", true, 1, true},
      {"SR strict (%) ↑ — 1 cm / 15°", "sr_strict", true, 1, true},
      {"C (rad) ↓", "c", false, 2, false},
      {"S (rad step⁻²) ↓", "s", false, 3, false},
      {"J (rad step⁻³) ↓", "j", false, 3, false},
  };
  return kBlocks;
}

/// One metric's cells from the v_table1 view (db/README.md): count, mean and population std
/// per family (and 'all') and eval run. SR counts every task and has no std.
std::string blockSql(const Metric& m, const std::string& ids) {
  const std::string c = m.column;
  const std::string n = m.percent ? "sr_n" : c + "_n";
  const std::string mean = m.percent ? c + "_pct" : c + "_mean";
  const std::string sd = m.percent ? "0.0" : c + "_std";
  return "SELECT family, eval_run_id, " + n + ", " + mean + ", " + sd +
         " FROM v_table1 WHERE eval_run_id IN (" + ids + ")";
}

/// A Markdown table of one metric: families as rows, columns as given, best mean in bold.
void writeBlock(std::ostream& out, db::Database& db, const Metric& m,
                const std::vector<Column>& cols, const std::vector<std::string>& families) {
  const std::string ids = joinIds(cols);
  std::map<std::pair<std::string, int64_t>, Cell> cells;
  for (const Row& r : query(db, blockSql(m, ids))) {
    Cell c;
    c.n = static_cast<int>(num(r[2]));
    c.mean = num(r[3]);
    c.std = num(r[4]);
    cells[{*r[0], std::stoll(*r[1])}] = c;
  }
  out << "\n### " << m.title << "\n\n| family |";
  for (const Column& c : cols) out << " " << c.label << " |";
  out << "\n|---|";
  for (size_t i = 0; i < cols.size(); ++i) out << "---:|";
  out << "\n";
  std::vector<std::string> rows = families;
  rows.push_back("all");
  for (const std::string& f : rows) {
    std::vector<std::string> means(cols.size());
    std::optional<double> best;
    for (size_t i = 0; i < cols.size(); ++i) {
      const auto it = cells.find({f, cols[i].eval_run_id});
      if (it == cells.end() || it->second.n == 0) continue;
      means[i] = fixed(it->second.mean, m.digits);
      const double rounded = std::stod(means[i]);
      if (!best || (m.higher_better ? rounded > *best : rounded < *best)) best = rounded;
    }
    out << "| " << (f == "all" ? "**all**" : f) << " |";
    for (size_t i = 0; i < cols.size(); ++i) {
      if (means[i].empty()) {
        out << " – |";
        continue;
      }
      const Cell& c = cells.at({f, cols[i].eval_run_id});
      const bool bold = best && std::stod(means[i]) == *best;
      std::string cell = bold ? "**" + means[i] + "**" : means[i];
      if (m.percent) {
        cell += "%";
      } else {
        cell += " ± " + fixed(c.std, m.digits);
      }
      out << " " << cell << " |";
    }
    out << "\n";
  }
}

std::string text(const std::optional<std::string>& v) { return v ? *v : "NULL"; }

/// The paper's Table III parameter counts of its flow/diffusion head networks (millions).
std::string paperParameters(const std::string& head, const std::string& arch) {
  if (head != "flow" && head != "diffusion") return "–";
  if (arch == "mlp") return "1.40 M";
  if (arch == "unet") return "2.29 M";
  if (arch == "transformer") return "2.97 M";
  if (arch == "dit") return "3.20 M";
  return "–";
}

std::string formulationName(const std::string& head) {
  if (head == "flow") return "flow matching (FMP)";
  if (head == "diffusion") return "diffusion, DDPM ε (DMP)";
  if (head == "gmm") return "Gaussian mixture (Neural MP style)";
  if (head == "regression") return "regression (PerFACT style)";
  return head;
}

/// The ablation (several models on one suite): Table II (T and SR per family for each
/// formulation x network), the parameter counts, and SR/T against N and against the sampler's
/// steps (NFE) per model, all from v_table1 and eval_results.
void writeAblation(std::ostream& out, db::Database& db, const std::vector<Column>& cols,
                   const std::vector<std::string>& families) {
  std::map<int64_t, std::vector<Column>> by_model;
  for (const Column& c : cols) {
    if (c.model_id > 0 && c.plain && c.selection == "first-valid")
      by_model[c.model_id].push_back(c);
  }
  if (by_model.size() < 2) return;
  // Table II: per model, its default-steps run with the largest N.
  std::vector<Column> rows;
  for (auto& [id, runs] : by_model) {
    const Column* best = nullptr;
    for (const Column& c : runs) {
      if (c.defaultSteps() && (!best || c.candidates > best->candidates)) best = &c;
    }
    if (best) rows.push_back(*best);
  }
  const auto order = [](const Column& c) {
    const auto& heads = policy::headNames();
    const auto& archs = policy::headArchNames();
    return std::make_tuple(std::find(heads.begin(), heads.end(), c.head) - heads.begin(),
                           std::find(archs.begin(), archs.end(), c.arch) - archs.begin(),
                           c.model_id);
  };
  std::sort(rows.begin(), rows.end(),
            [&](const Column& a, const Column& b) { return order(a) < order(b); });
  const std::string sql =
      "SELECT eval_run_id, family, tasks, sr_pct, t_mean FROM v_table1 WHERE eval_run_id IN (" +
      joinIds(rows) + ")";
  std::map<std::pair<int64_t, std::string>, Row> cells;
  for (const Row& r : query(db, sql)) cells[{std::stoll(*r[0]), *r[1]}] = r;
  std::vector<std::string> fams = families;
  fams.push_back("all");
  out << "\n### Ablation — formulations × head networks (paper Table II)\n\nOne backbone "
         "(PointNet++ set abstraction + "
         "transformer encoder) with each head; per model its best-of-N run with the most "
         "candidates at the sampler's default "
         "steps (flow: 20 Euler steps, diffusion: the model's DDPM steps). T in s, SR in %. The "
         "regression head returns one "
         "deterministic path, so best-of-N has nothing to choose from: it runs as det-1 only.\n\n| "
         "formulation | network | planner | parameters |";
  for (const std::string& f : fams) out << " " << f << " T | " << f << " SR |";
  out << "\n|---|---|---|---:|";
  for (size_t i = 0; i < fams.size(); ++i) out << "---:|---:|";
  out << "\n";
  for (const Column& c : rows) {
    out << "| " << formulationName(c.head) << " | " << c.arch << " | " << c.label << " | "
        << c.parameters << " |";
    for (const std::string& f : fams) {
      const auto it = cells.find({c.eval_run_id, f});
      if (it == cells.end()) {
        out << " – | – |";
      } else {
        out << " " << fixed(num(it->second[4]), 3) << " | " << fixed(num(it->second[3]), 1) << " |";
      }
    }
    out << "\n";
  }
  out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql << ";\n```\n</details>\n";

  // Parameter counts.
  const std::string sql_params =
      "SELECT id, name, json_extract(config_json, '$.head'), json_extract(config_json, "
      "'$.head_arch'), "
      "json_extract(stats_json, '$.parameters'), json_extract(stats_json, '$.steps') FROM models "
      "WHERE id IN (" +
      [&] {
        std::string ids;
        for (const auto& [id, runs] : by_model)
          ids += (ids.empty() ? "" : ",") + std::to_string(id);
        return ids;
      }() +
      ") ORDER BY id";
  out << "\n### Parameter counts (paper Table III)\n\nThe paper's counts are for its own widths; "
         "fmp's heads share fmp's "
         "encoder (d, layers, tokens), so compare the differences between heads, not the "
         "totals.\n\n"
         "| model | name | head | network | parameters | training steps | paper "
         "|\n|---:|---|---|---|---:|---:|---:|\n";
  for (const Row& r : query(db, sql_params)) {
    const std::string head = r[2] ? *r[2] : "flow", arch = r[3] ? *r[3] : "mlp";
    out << "| " << text(r[0]) << " | " << text(r[1]) << " | " << head << " | " << arch << " | "
        << text(r[4]) << " | " << text(r[5]) << " | " << paperParameters(head, arch) << " |\n";
  }
  out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql_params << ";\n```\n</details>\n";

  // SR and T against N, and against the sampler's steps, per model.
  const std::string sql_runs =
      "SELECT r.eval_run_id, count(*), 100.0 * avg(r.success_5cm), avg(CASE WHEN r.status <> "
      "'error' THEN r.time_s END) "
      "FROM eval_results r WHERE r.eval_run_id IN (" +
      joinIds(cols) + ") GROUP BY r.eval_run_id";
  std::map<int64_t, Row> stats;
  for (const Row& r : query(db, sql_runs)) stats[std::stoll(*r[0])] = r;
  std::ostringstream n_table, nfe_table;
  for (auto& [id, runs] : by_model) {
    std::vector<Column> n_runs;
    std::map<int, std::vector<Column>> steps_runs;  // per N
    for (const Column& c : runs) {
      if (c.defaultSteps()) n_runs.push_back(c);
      if (c.family == "fmp" || c.family == "dmp") steps_runs[c.candidates].push_back(c);
    }
    std::sort(n_runs.begin(), n_runs.end(),
              [](const Column& a, const Column& b) { return a.candidates < b.candidates; });
    if (n_runs.size() >= 2) {
      for (const Column& c : n_runs) {
        const Row& r = stats[c.eval_run_id];
        n_table << "| " << c.head << " / " << c.arch << " (#" << id << ") | " << c.label << " | "
                << c.candidates << " | " << text(r[1]) << " | " << fixed(num(r[2]), 1) << " | "
                << fixed(num(r[3]), 4) << " |\n";
      }
    }
    for (auto& [n, list] : steps_runs) {
      if (list.size() < 2) continue;
      // Steps per policy call: flow's Euler steps; diffusion's denoising steps (0 = all DDPM
      // steps).
      const auto steps = [](const Column& c) {
        if (c.family == "fmp") return c.flow_steps;
        return c.denoise_steps > 0 ? c.denoise_steps : c.diffusion_steps;
      };
      std::sort(list.begin(), list.end(), [&](const Column& a, const Column& b) {
        return std::make_pair(steps(a), a.flow_steps) < std::make_pair(steps(b), b.flow_steps);
      });
      for (const Column& c : list) {
        const Row& r = stats[c.eval_run_id];
        const int k = steps(c);
        const std::string sampler = c.family == "fmp"                  ? "Euler"
                                    : k == c.diffusion_steps || k == 0 ? "DDPM"
                                                                       : "DDIM";
        nfe_table << "| " << c.head << " / " << c.arch << " (#" << id << ") | " << c.label << " | "
                  << n << " | " << sampler << " | "
                  << (k > 0 ? std::to_string(k) : std::string("all")) << " | " << text(r[1])
                  << " | " << fixed(num(r[2]), 1) << " | " << fixed(num(r[3]), 4) << " |\n";
      }
    }
  }
  if (!n_table.str().empty()) {
    out << "\n### SR and T against N per head (paper Fig. 3 / Fig. 6)\n\n| model | planner | N | "
           "tasks | SR (%) | T (s) |\n"
           "|---|---|---:|---:|---:|---:|\n"
        << n_table.str();
    out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql_runs << ";\n```\n</details>\n";
  }
  if (!nfe_table.str().empty()) {
    out << "\n### SR and T against the sampler's steps (NFE per policy call, paper Fig. 5)\n\nOne "
           "network evaluation per "
           "step: flow's Euler steps, diffusion's DDPM (all steps) or DDIM steps.\n\n"
           "| model | planner | N | sampler | NFE per call | tasks | SR (%) | T (s) "
           "|\n|---|---|---:|---|---:|---:|---:|---:|\n"
        << nfe_table.str();
    out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql_runs << ";\n```\n</details>\n";
  }
}

/// The `views` most informative tasks as viewer pages, linked from a table: the best planner's
/// failures first (best = highest SR over the table-study runs), then the tasks most runs failed.
void writeViews(db::Database& db, const ReportSettings& settings, std::ostringstream& out,
                ReportResult& result) {
  const std::string table = "json_extract(e.settings_json, '$.study') IS NOT 'diversity'";
  const std::vector<Row> best = query(
      db,
      "SELECT e.id, e.planner FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id WHERE " +
          table + " GROUP BY e.id ORDER BY avg(r.success_5cm) DESC, e.id LIMIT 1");
  if (best.empty()) return;
  const std::string sql =
      "SELECT r.problem_id, p.family, max(CASE WHEN r.eval_run_id = " + text(best[0][0]) +
      " THEN 1 - r.success_5cm ELSE 0 END) AS best_failed, sum(1 - r.success_5cm) AS failed, "
      "count(*) AS runs "
      "FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id JOIN problems p ON p.id = "
      "r.problem_id WHERE " +
      table + " GROUP BY r.problem_id ORDER BY best_failed DESC, failed DESC, r.problem_id LIMIT " +
      std::to_string(settings.views);
  out << "\n## Views\n\nBrowser pages (`fmp view`; open from disk) of the " << settings.views
      << " most informative tasks: those " << text(best[0][1])
      << " (the best SR) failed first, then those most runs failed. "
      << "Each shows every planner's path and the re-drawn best-of-N fan.\n\n| task | family | "
      << text(best[0][1]) << " failed | runs failed | page |\n|---:|---|---|---:|---|\n";
  // A Markdown table cell: no pipes, no line breaks.
  auto cell = [](std::string t) {
    for (char& c : t) c = (c == '|' || c == '\n' || c == '\r') ? ' ' : c;
    return t;
  };
  for (const Row& r : query(db, sql)) {
    const std::string dir = "views/task-" + text(r[0]);
    ViewOptions v;
    v.db_path = settings.results_path;
    v.task = std::stoll(text(r[0]));
    v.out_dir = (std::filesystem::path(settings.out_dir) / dir).string();
    std::string link;
    try {
      const ViewSummary s = writeView(v);
      result.views.push_back(s.index_path);
      link = "[" + dir + "/index.html](" + dir + "/index.html)" +
             (s.notes.empty() ? "" : " (" + cell(s.notes.front()) + ")");
    } catch (const std::exception& e) {  // one page that cannot be written does not cost the report
      link = "not written: " + cell(e.what());
    }
    out << "| " << text(r[0]) << " | " << text(r[1]) << " | " << (text(r[2]) == "1" ? "yes" : "no")
        << " | " << text(r[3]) << "/" << text(r[4]) << " | " << link << " |\n";
  }
  out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql << ";\n```\n</details>\n";
}

}  // namespace

ReportResult writeReport(const ReportSettings& settings) {
  db::Database db = db::Database::open(settings.results_path, db::OpenMode::ReadOnly);
  std::filesystem::create_directories(settings.out_dir);
  ReportResult result;
  result.markdown_path = (std::filesystem::path(settings.out_dir) / "report.md").string();
  std::ostringstream out;

  const std::vector<Row> suites = query(db,
                                        "SELECT s.hash, s.name, s.problem_count, s.families_json, "
                                        "s.settings_json, r.seed, r.code_version, r.started_at "
                                        "FROM suites s JOIN runs r ON r.id = s.run_id WHERE s.hash "
                                        "IN (SELECT suite_hash FROM eval_runs) "
                                        "GROUP BY s.hash ORDER BY min(s.id)");
  if (suites.empty())
    throw Error(settings.results_path + ": no eval results for any suite (run fmp eval first)");

  out << "# fmp evaluation report\n\n";
  out << "Written " << db::utcNow() << " by fmp " << codeVersion() << " from `"
      << settings.results_path
      << "`. Every number below is computed by the SQL shown under its table; run it with "
      << "`fmp db query " << settings.results_path
      << " \"SQL\"` to reproduce it (Table I blocks read the `v_table1` view, db/README.md; in the "
         "other tables std = sqrt of the last column).\n";

  // Machines: every run that wrote a result or a diversity row.
  out << "\n## Setup\n\n**Machines** (runs that wrote results):\n\n| run | host | CPU | hardware "
         "threads | OS | started | code version | seed |\n|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : query(db,
                            "SELECT id, host, json_extract(settings_json, '$.machine.cpu'), "
                            "json_extract(settings_json, '$.machine.hardware_threads'), "
                            "json_extract(settings_json, '$.machine.os'), started_at, "
                            "code_version, seed FROM runs WHERE kind = 'eval' AND "
                            "(id IN (SELECT run_id FROM eval_results) OR id IN (SELECT run_id FROM "
                            "diversity_results)) ORDER BY id")) {
    out << "| " << text(r[0]) << " | " << text(r[1]) << " | " << text(r[2]) << " | " << text(r[3])
        << " | " << text(r[4]) << " | " << text(r[5]) << " | " << text(r[6]) << " | " << text(r[7])
        << " |\n";
  }
  out << "\n**Models:**\n\n";
  const std::vector<Row> models =
      query(db,
            "SELECT id, name, path, file_hash, dataset_hash, stats_json, config_json FROM models "
            "WHERE id IN "
            "(SELECT model_id FROM eval_runs WHERE model_id IS NOT NULL) ORDER BY id");
  if (models.empty()) out << "- none (classical planners only)\n";
  for (const Row& r : models) {
    out << "- model " << text(r[0]) << " `" << text(r[1]) << "` (" << text(r[2]) << "), file "
        << text(r[3]) << ", dataset " << text(r[4]) << "\n";
    if (r[5]) {
      nlohmann::json stats = nlohmann::json::parse(*r[5], nullptr, false);
      if (stats.is_object()) {
        nlohmann::json budget = nlohmann::json::object();
        for (auto it = stats.begin(); it != stats.end(); ++it) {
          if (!it.value().is_array() && !it.value().is_object()) budget[it.key()] = it.value();
        }
        out << "  - training budget and final stats: `" << budget.dump() << "`\n";
      }
    }
  }
  out << "\n**Metric definitions** (per task; per family mean ± population std):\n\n"
      << "- **T**: wall-clock planning time from problem in to chosen path out (for fmp-N: policy "
         "sampling + best-of-N "
         "collision checking, plus the guidance steps of +guide and the optimiser repair of +opt), "
         "same machine and run for every planner; over all tasks except `error` rows.\n"
      << "- **SR**: share of tasks whose path ends with the end-effector within 5 cm and 15° of "
         "the goal pose "
         "(strict: 1 cm / 15°), stays within joint limits and is free of scene and self collision "
         "at every waypoint "
         "and on every segment (checked at a fixed joint resolution); over all tasks (errors and "
         "timeouts count as failures).\n"
      << "- **C** = Σ‖q_{t+1} − q_t‖₂ (rad), **S** = mean‖q_{t+1} − 2q_t + q_{t−1}‖₂ (rad/step²), "
         "**J** = mean‖q_{t+2} − 3q_{t+1} + 3q_t − q_{t−1}‖₂ (rad/step³), on paths interpolated to "
         "the dataset's "
         "per-joint step (eval settings `metrics.max_step_rad`); over successful tasks.\n"
      << "- **Best-of-N** (paper Alg. 3): each candidate is truncated at its first waypoint that "
         "reaches the goal "
         "(5 cm / 15°); its cost is the number of waypoints whose robot–scene signed distance is "
         "below δ_safe (or in "
         "self collision); the first candidate of cost 0 that reaches the goal is returned. "
         "Candidates checked counts "
         "candidates examined up to the choice.\n"
      << "- Statuses: `success`, `no_path`, `collision` (also joint-limit violations), "
         "`goal_missed`, `timeout`, `error`.\n";

  for (const Row& srow : suites) {
    const std::string hash = *srow[0];
    out << "\n## Suite `" << text(srow[1]) << "` — " << hash << "\n\n"
        << text(srow[2]) << " problems, per family `" << text(srow[3]) << "`; made with seed "
        << text(srow[5]) << " by fmp " << text(srow[6]) << " at " << text(srow[7]) << "; settings `"
        << text(srow[4]) << "`.\n";

    std::vector<Column> all;
    for (const Row& r : query(db,
                              "SELECT e.id, e.planner, e.settings_json, e.model_id, "
                              "json_extract(m.config_json, '$.head'), "
                              "json_extract(m.config_json, '$.head_arch'), "
                              "json_extract(m.stats_json, '$.parameters'), "
                              "json_extract(m.config_json, '$.diffusion_steps') FROM eval_runs e "
                              "LEFT JOIN models m ON m.id = e.model_id WHERE e.suite_hash = '" +
                                  hash +
                                  "' AND json_extract(e.settings_json, '$.study') IS NOT "
                                  "'diversity' ORDER BY e.id")) {
      Column c;
      c.eval_run_id = std::stoll(*r[0]);
      c.label = *r[1];
      c.settings = nlohmann::json::parse(*r[2], nullptr, false);
      c.kind = c.settings.value("kind", c.label);
      c.family = c.settings.value("family", std::string("fmp"));
      c.candidates = c.settings.value("candidates", 0);
      c.flow_steps = c.settings.value("flow_steps", 0);
      c.denoise_steps = c.settings.value("denoise_steps", 0);
      c.model_id = r[3] ? std::stoll(*r[3]) : 0;
      c.head = r[4] ? *r[4] : "flow";  // model rows from before the heads
      c.arch = r[5] ? *r[5] : "mlp";
      c.parameters = r[6] ? std::stoll(*r[6]) : 0;
      c.diffusion_steps = r[7] ? std::stoi(*r[7]) : 0;
      c.selection = c.settings.value("selection", std::string());
      c.plain = !c.settings.contains("guidance") && !c.settings.contains("repair") &&
                c.settings.value("goal_completion", true);
      const auto n = query(db, "SELECT count(*) FROM eval_results WHERE eval_run_id = " + *r[0]);
      if (num(n[0][0]) == 0) continue;
      all.push_back(std::move(c));
    }
    // Several models (the ablation): a policy label names its model's network and id.
    std::set<int64_t> model_ids;
    for (const Column& c : all) {
      if (c.model_id > 0) model_ids.insert(c.model_id);
    }
    if (model_ids.size() > 1) {
      for (Column& c : all) {
        if (c.model_id > 0) c.label += " [" + c.arch + " #" + std::to_string(c.model_id) + "]";
      }
    }
    // One column per label: the latest eval run of that label.
    std::map<std::string, Column> latest;
    for (const Column& c : all) latest[c.label] = c;
    std::vector<Column> cols;
    for (const auto& [label, c] : latest) cols.push_back(c);
    const auto rank = [](const Column& c) {
      if (c.kind == "rrtc") return std::make_tuple(0, 0, 0, c.label);
      if (c.kind == "bitstar") return std::make_tuple(1, 0, 0, c.label);
      if (c.kind == "expert") return std::make_tuple(3, 0, 0, c.label);
      if (c.kind != "fmp") return std::make_tuple(2, 0, 0, c.label);
      return std::make_tuple(4, c.candidates, c.flow_steps, c.label);
    };
    std::sort(cols.begin(), cols.end(),
              [&](const Column& a, const Column& b) { return rank(a) < rank(b); });
    std::vector<Column> table;  // Table I: default flow steps only
    for (const Column& c : cols) {
      if (c.defaultSteps()) table.push_back(c);
    }
    if (all.size() != cols.size()) {
      out << "\nSeveral eval runs share a label; each column uses the latest (eval runs "
          << joinIds(cols) << "; all: " << joinIds(all) << ").\n";
    }
    std::set<std::string> fam_set;
    for (const Row& r : query(
             db,
             "SELECT DISTINCT p.family FROM suite_problems sp JOIN suites s ON s.id = sp.suite_id "
             "JOIN problems p ON p.id = sp.problem_id WHERE s.hash = '" +
                 hash + "'")) {
      fam_set.insert(*r[0]);
    }
    const std::vector<std::string> families = familyOrder(fam_set);

    if (!table.empty()) {
      out << "\n### Table I — planners × task families (best value in bold)\n";
      out << "\nColumns: ";
      for (const Column& c : table) {
        out << "`" << c.label << "` = eval run " << c.eval_run_id << " (config "
            << c.settings.value("config_hash", std::string());
        if (c.kind == "fmp") {
          out << (!c.settings.contains("goal_completion")
                      ? ", goal completion not recorded (before it existed: truncated)"
                  : c.settings.value("goal_completion", true)
                      ? ", goal completion on: the chosen path is joined to the goal configuration"
                      : ", goal completion off: truncated at the goal region (paper protocol)");
        }
        out << "); ";
      }
      out << "\n";
      for (const Metric& m : metricBlocks()) {
        writeBlock(out, db, m, table, families);
        out << "\n<details><summary>SQL</summary>\n\n```sql\n"
            << blockSql(m, joinIds(table)) << ";\n```\n</details>\n";
      }
      // Extra per-task columns: statuses, candidates checked, clearance.
      out << "\n### Outcomes per planner\n\nClearances are the least over the configurations the "
             "collision check visits "
             "(waypoints and segment samples); path sanity is of the paths as the planners "
             "returned them.\n\n"
             "| planner | tasks | success | no_path | collision | goal_missed | timeout | error | "
             "candidates checked (mean) | "
             "min scene clearance m (mean, successes) | min self clearance m (mean, successes) | "
             "max step rad (largest) | "
             "waypoints (mean) | goal distance rad (mean, successes) "
             "|\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
      const std::string sql_status =
          "SELECT r.eval_run_id, count(*), sum(r.status = 'success'), sum(r.status = 'no_path'), "
          "sum(r.status = 'collision'), "
          "sum(r.status = 'goal_missed'), sum(r.status = 'timeout'), sum(r.status = 'error'), "
          "avg(r.candidates_checked), "
          "avg(CASE WHEN r.status = 'success' THEN r.min_clearance_m END), "
          "avg(CASE WHEN r.status = 'success' THEN r.min_self_clearance_m END), "
          "max(r.max_step_rad), avg(r.waypoints), "
          "avg(CASE WHEN r.status = 'success' THEN r.goal_distance_rad END) FROM eval_results r "
          "WHERE r.eval_run_id IN (" +
          joinIds(table) + ") GROUP BY r.eval_run_id";
      std::map<int64_t, Row> by_run;
      for (const Row& r : query(db, sql_status)) by_run[std::stoll(*r[0])] = r;
      for (const Column& c : table) {
        const Row& r = by_run[c.eval_run_id];
        out << "| " << c.label;
        for (int k = 1; k <= 7; ++k) out << " | " << text(r[static_cast<size_t>(k)]);
        out << " | " << (r[8] ? fixed(num(r[8]), 1) : "–") << " | "
            << (r[9] ? fixed(num(r[9]), 4) : "–") << " | " << (r[10] ? fixed(num(r[10]), 4) : "–")
            << " | " << (r[11] ? fixed(num(r[11]), 4) : "–") << " | "
            << (r[12] ? fixed(num(r[12]), 1) : "–") << " | " << (r[13] ? fixed(num(r[13]), 4) : "–")
            << " |\n";
      }
      out << "\n<details><summary>SQL</summary>\n\n```sql\n"
          << sql_status << ";\n```\n</details>\n";
      {
        std::vector<std::pair<int64_t, std::string>> runs;
        for (const Column& c : table) runs.push_back({c.eval_run_id, c.label});
        writeFailureBreakdown(out, db, runs);
      }

      // The Pareto view: one point per planner (and per N), all tasks of the suite.
      const std::string sql_pareto =
          "SELECT r.eval_run_id, 100.0 * avg(r.success_5cm), avg(CASE WHEN r.status <> 'error' "
          "THEN r.time_s END) "
          "FROM eval_results r WHERE r.eval_run_id IN (" +
          joinIds(cols) + ") GROUP BY r.eval_run_id";
      std::map<int64_t, Row> pareto;
      for (const Row& r : query(db, sql_pareto)) pareto[std::stoll(*r[0])] = r;
      out << "\n### SR versus T (one point per planner and per N)\n\nA planner is on the front "
             "when no other has both a "
             "higher SR and a lower T.\n\n| planner | SR (%) | T (s) | on the front "
             "|\n|---|---:|---:|---|\n";
      for (const Column& c : cols) {
        const Row& r = pareto[c.eval_run_id];
        bool front = true;
        for (const auto& [id, o] : pareto) {
          if (id != c.eval_run_id && num(o[1]) >= num(r[1]) && num(o[2]) <= num(r[2]) &&
              (num(o[1]) > num(r[1]) || num(o[2]) < num(r[2]))) {
            front = false;
          }
        }
        out << "| " << c.label << " | " << fixed(num(r[1]), 1) << " | " << fixed(num(r[2]), 4)
            << " | " << (front ? "yes" : "") << " |\n";
      }
      out << "\n![SR versus T](sr_vs_t.png)\n\n<details><summary>SQL</summary>\n\n```sql\n"
          << sql_pareto << ";\n```\n</details>\n";

      // Time split of the fmp planners.
      std::vector<Column> fmp;
      for (const Column& c : cols) {
        if (c.kind == "fmp") fmp.push_back(c);
      }
      if (!fmp.empty()) {
        const std::string sql_split =
            "SELECT r.eval_run_id, count(*), avg(r.time_s), "
            "avg(json_extract(r.details_json, '$.sample_s') - "
            "coalesce(json_extract(r.details_json, '$.guidance_s'), 0)), "
            "avg(json_extract(r.details_json, '$.check_s')), sum(json_extract(r.details_json, "
            "'$.configurations_checked')), "
            "sum(json_extract(r.details_json, '$.check_s')), "
            "avg(coalesce(json_extract(r.details_json, '$.guidance_s'), 0)), "
            "avg(coalesce(json_extract(r.details_json, '$.repair_s'), 0)), "
            "count(json_extract(r.details_json, '$.repair_s')), "
            "sum(coalesce(json_extract(r.details_json, '$.repair.repaired'), 0)) "
            "FROM eval_results r WHERE r.eval_run_id IN (" +
            joinIds(fmp) + ") AND r.status <> 'error' GROUP BY r.eval_run_id";
        out << "\n### fmp time split (mean per task)\n\nSampling is the policy without its "
               "guidance steps; checking is "
               "best-of-N; optimisation is the repair of fmp-N+opt (tasks where no candidate was "
               "valid), whose verified "
               "paths the evaluator then judges like any other.\n\n| planner | tasks | T (s) | "
               "policy sampling (s) | "
               "guidance (s) | best-of-N checking (s) | optimisation (s) | repairs tried / "
               "verified | checked configurations/s |\n"
               "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        std::map<int64_t, Row> split;
        for (const Row& r : query(db, sql_split)) split[std::stoll(*r[0])] = r;
        for (const Column& c : fmp) {
          if (!split.count(c.eval_run_id)) continue;
          const Row& r = split[c.eval_run_id];
          const double rate = num(r[6]) > 0 && num(r[5]) > 0 ? num(r[5]) / num(r[6]) : std::nan("");
          out << "| " << c.label << " | " << text(r[1]) << " | " << fixed(num(r[2]), 4) << " | "
              << fixed(num(r[3]), 4) << " | " << fixed(num(r[7]), 4) << " | " << fixed(num(r[4]), 4)
              << " | " << fixed(num(r[8]), 4) << " | "
              << (num(r[9]) > 0 ? text(r[9]) + " / " + text(r[10]) : "–") << " | "
              << (std::isfinite(rate) ? fixed(rate, 0) : "–") << " |\n";
        }
        out << "\n<details><summary>SQL</summary>\n\n```sql\n"
            << sql_split << ";\n```\n</details>\n";

        // Sweeps: N at default flow steps; flow steps per N.
        std::map<int, std::vector<Column>> by_n;  // flow steps sweep, per N
        std::vector<Column> n_sweep;
        for (const Column& c : fmp) {
          if (c.selection != "first-valid" || !c.plain) continue;
          if (c.flow_steps == 20) n_sweep.push_back(c);
          by_n[c.candidates].push_back(c);
        }
        const auto sweepTable = [&](const std::string& title, const std::vector<Column>& runs,
                                    const std::string& x, const std::string& png) {
          const std::string sql =
              "SELECT r.eval_run_id, count(*), 100.0 * avg(r.success_5cm), avg(CASE WHEN r.status "
              "<> 'error' THEN r.time_s END), "
              "avg(r.candidates_checked) FROM eval_results r WHERE r.eval_run_id IN (" +
              joinIds(runs) + ") GROUP BY r.eval_run_id";
          std::map<int64_t, Row> rows;
          for (const Row& r : query(db, sql)) rows[std::stoll(*r[0])] = r;
          out << "\n### " << title << "\n\n| planner | " << x
              << " | tasks | SR (%) | T (s) | candidates checked "
                 "|\n|---|---:|---:|---:|---:|---:|\n";
          for (const Column& c : runs) {
            const Row& r = rows[c.eval_run_id];
            out << "| " << c.label << " | " << (x == "N" ? c.candidates : c.flow_steps) << " | "
                << text(r[1]) << " | " << fixed(num(r[2]), 1) << " | " << fixed(num(r[3]), 4)
                << " | " << fixed(num(r[4]), 1) << " |\n";
          }
          out << "\n![" << title << "](" << png
              << ")\n\n<details><summary>SQL</summary>\n\n```sql\n"
              << sql << ";\n```\n</details>\n";
        };
        if (n_sweep.size() >= 2) {
          std::sort(n_sweep.begin(), n_sweep.end(),
                    [](const Column& a, const Column& b) { return a.candidates < b.candidates; });
          sweepTable("Best-of-N sweep: SR and T vs N (flow steps 20)", n_sweep, "N", "sr_vs_n.png");
        }
        for (auto& [n, runs] : by_n) {
          if (runs.size() < 2) continue;
          std::sort(runs.begin(), runs.end(),
                    [](const Column& a, const Column& b) { return a.flow_steps < b.flow_steps; });
          sweepTable("Flow-step sweep: SR and T vs Euler steps (N = " + std::to_string(n) + ")",
                     runs, "flow steps", "sr_vs_flow_steps.png");
        }
      }
    }

    if (model_ids.size() > 1) writeAblation(out, db, cols, families);

    // Diversity study.
    const std::string sql_div =
        "SELECT er.planner, d.problem_id, p.family, d.candidates, d.joint_diversity_rad, "
        "d.joint_diversity_std, d.ee_diversity_m, "
        "d.ee_diversity_std, d.goal_reaching, d.collision_free, d.both_ok, d.time_s FROM "
        "diversity_results d "
        "JOIN eval_runs er ON er.id = d.eval_run_id JOIN problems p ON p.id = d.problem_id WHERE "
        "er.suite_hash = '" +
        hash + "' ORDER BY er.id, d.id";
    const std::vector<Row> div = query(db, sql_div);
    if (!div.empty()) {
      out << "\n### Best-of-N sampling: path diversity for fixed queries\n\nMean pairwise "
             "per-waypoint distance across the N "
             "sampled paths (± std over pairs); goal-reaching and collision-free (cost 0 at "
             "δ_safe) counts out of N.\n\n"
             "| planner | problem | family | N | joint diversity (rad) | EE diversity (m) | "
             "goal-reaching | collision-free | both |\n"
             "|---|---:|---|---:|---:|---:|---:|---:|---:|\n";
      for (const Row& r : div) {
        out << "| " << text(r[0]) << " | " << text(r[1]) << " | " << text(r[2]) << " | "
            << text(r[3]) << " | "
            << (r[4] ? fixed(num(r[4]), 3) + " ± " + fixed(num(r[5]), 3) : "–") << " | "
            << (r[6] ? fixed(num(r[6]), 3) + " ± " + fixed(num(r[7]), 3) : "–") << " | "
            << text(r[8]) << "/" << text(r[3]) << " | " << text(r[9]) << "/" << text(r[3]) << " | "
            << text(r[10]) << "/" << text(r[3]) << " |\n";
      }
      out << "\n<details><summary>SQL</summary>\n\n```sql\n" << sql_div << ";\n```\n</details>\n";
    }
  }

  // Plots from the same database.
  if (!settings.plot_script.empty()) {
    if (!std::filesystem::exists(settings.plot_script)) {
      result.plot_message = settings.plot_script + ": plot script not found";
    } else {
      const std::string cmd = settings.python + " '" + settings.plot_script + "' --results '" +
                              settings.results_path + "' --out '" + settings.out_dir + "' 2>&1";
      std::string output;
      if (FILE* pipe = popen(cmd.c_str(), "r")) {
        char buf[512];
        while (fgets(buf, sizeof(buf), pipe)) output += buf;
        const int rc = pclose(pipe);
        if (rc != 0) result.plot_message = "plot script failed (" + cmd + "): " + output;
      } else {
        result.plot_message = "cannot run " + cmd;
      }
      for (const char* png :
           {"sr_vs_t.png", "sr_vs_n.png", "time_vs_n.png", "sr_vs_flow_steps.png"}) {
        const auto p = std::filesystem::path(settings.out_dir) / png;
        if (std::filesystem::exists(p)) result.plots.push_back(p.string());
      }
    }
  }
  if (!result.plot_message.empty()) out << "\n> Plots: " << result.plot_message << "\n";
  if (settings.views > 0) writeViews(db, settings, out, result);
  std::ofstream file(result.markdown_path);
  if (!file) throw Error(result.markdown_path + ": cannot write the report");
  file << out.str();
  if (!file) throw Error(result.markdown_path + ": write failed");
  return result;
}

}  // namespace fmp::evaluator
