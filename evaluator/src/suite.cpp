// Suites: generation from held-out specs (or existing problems), content hash, immutability.
#include "fmp/evaluator/suite.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/rng.h"
#include "fmp/db/provenance.h"

namespace fmp::evaluator {
namespace {

std::string blobText(const db::Statement& st, int column) {
  const std::vector<uint8_t> b = st.columnBlob(column);
  return std::string(b.begin(), b.end());
}

/// Problems made from the held-out spec `family` (its scenes' spec), in generation order.
std::vector<int64_t> generatedProblems(db::Database& db, const std::string& family) {
  db::Statement st = db.prepare(
      "SELECT p.id FROM problems p JOIN scenes s ON s.id = p.scene_id JOIN specs sp ON sp.id = "
      "s.spec_id "
      "WHERE sp.name = ?1 AND sp.split = 'heldout' AND p.split = 'heldout' "
      "ORDER BY s.scene_index, s.id, p.problem_index, p.id");
  st.bind(1, family);
  std::vector<int64_t> ids;
  while (st.step()) ids.push_back(st.columnInt64(0));
  return ids;
}

std::vector<std::string> suiteNames(db::Database& db) {
  std::vector<std::string> names;
  db::Statement st = db.prepare(
      "SELECT name || ' (' || hash || ', ' || problem_count || ' problems)' FROM suites ORDER BY "
      "id");
  while (st.step()) names.push_back(st.columnText(0));
  return names;
}

SuiteInfo readSuite(db::Database& db, int64_t id) {
  SuiteInfo s;
  db::Statement st = db.prepare("SELECT id, name, hash, problem_count FROM suites WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) throw Error(db.path() + ": no suite with id " + std::to_string(id));
  s.id = st.columnInt64(0);
  s.name = st.columnText(1);
  s.hash = st.columnText(2);
  s.problem_count = static_cast<int>(st.columnInt64(3));
  db::Statement f = db.prepare(
      "SELECT p.family, count(*) FROM suite_problems sp JOIN problems p ON p.id = sp.problem_id "
      "WHERE sp.suite_id = ?1 GROUP BY p.family");
  f.bind(1, id);
  while (f.step()) s.families[f.columnText(0)] = static_cast<int>(f.columnInt64(1));
  return s;
}

}  // namespace

const std::vector<std::string>& heldoutFamilies() {
  static const std::vector<std::string> kFamilies = {"tabletop", "box",    "bins",
                                                     "shelf1",   "shelf2", "shelf3"};
  return kFamilies;
}

std::string hashProblems(db::Database& db, const std::vector<int64_t>& problem_ids) {
  db::Statement st = db.prepare(
      "SELECT p.family, r.urdf_hash, p.start, p.start_shape, p.goal, p.goal_shape, p.goal_pose, "
      "s.base_pose, s.obstacles_json, s.points, s.points_shape FROM problems p "
      "JOIN robots r ON r.id = p.robot_id JOIN scenes s ON s.id = p.scene_id WHERE p.id = ?1");
  std::string text;
  for (int64_t id : problem_ids) {
    st.reset();
    st.bind(1, id);
    if (!st.step())
      throw Error(db.path() + ": suite problem " + std::to_string(id) + " is missing");
    std::string row;
    for (int c = 0; c < 11; ++c) {
      std::string field =
          st.columnType(c) == db::ColumnType::Blob ? blobText(st, c) : st.columnText(c);
      // The URDF hash and each row's hash enter by their digits (hashDigits), so a suite hashes
      // as it did when it was made, before those hashes carried their prefix.
      if (c == 1) field = hashDigits(field);
      // Length-prefixed fields, so no two different rows serialise alike.
      row += std::to_string(field.size()) + ":" + field + ";";
    }
    text += hashDigits(contentHash(row));
  }
  return contentHash(std::to_string(problem_ids.size()) + "|" + text);
}

std::string computeSuiteHash(db::Database& db, int64_t suite_id) {
  std::vector<int64_t> ids;
  for (const SuiteTask& t : suiteTasks(db, suite_id)) ids.push_back(t.problem_id);
  return hashProblems(db, ids);
}

SuiteInfo findSuite(db::Database& db, const std::string& name_or_hash) {
  db::Statement st = db.prepare(
      name_or_hash.empty() ? "SELECT id FROM suites ORDER BY id"
                           : "SELECT id FROM suites WHERE name = ?1 OR hash = ?1 ORDER BY id");
  if (!name_or_hash.empty()) st.bind(1, name_or_hash);
  std::vector<int64_t> ids;
  while (st.step()) ids.push_back(st.columnInt64(0));
  if (ids.size() == 1) return readSuite(db, ids[0]);
  std::string listed;
  for (const std::string& s : suiteNames(db)) listed += (listed.empty() ? "" : "; ") + s;
  if (ids.empty()) {
    throw Error(
        db.path() + ": no suite" + (name_or_hash.empty() ? "" : " named '" + name_or_hash + "'") +
        " (suites here: " + (listed.empty() ? "none; make one with fmp suite make" : listed) + ")");
  }
  // Several rows: identical copies (same hash) are one suite; otherwise the choice is ambiguous.
  const SuiteInfo first = readSuite(db, ids[0]);
  for (int64_t id : ids) {
    if (readSuite(db, id).hash != first.hash) {
      throw Error(db.path() + ": several suites match '" + name_or_hash + "'; name one by hash (" +
                  listed + ")");
    }
  }
  return readSuite(db, ids.back());
}

void verifySuite(db::Database& db, const SuiteInfo& suite) {
  const std::string now = computeSuiteHash(db, suite.id);
  if (now != suite.hash) {
    throw Error(db.path() + ": suite '" + suite.name +
                "' was modified after it was made: recorded hash " + suite.hash +
                ", its problems now hash to " + now + " (suites are immutable; make a new one)");
  }
}

std::vector<SuiteTask> suiteTasks(db::Database& db, int64_t suite_id) {
  db::Statement st = db.prepare(
      "SELECT p.id, p.scene_id, sp.position, p.family FROM suite_problems sp JOIN problems p ON "
      "p.id = sp.problem_id "
      "WHERE sp.suite_id = ?1 ORDER BY sp.position");
  st.bind(1, suite_id);
  std::vector<SuiteTask> tasks;
  while (st.step()) {
    tasks.push_back({st.columnInt64(0), st.columnInt64(1), static_cast<int>(st.columnInt64(2)),
                     st.columnText(3)});
  }
  return tasks;
}

SuiteInfo makeSuite(const SuiteSettings& settings, const RobotModel& robot,
                    const SuiteProgress& progress) {
  if (settings.name.empty()) throw Error("fmp suite make: --name must not be empty");
  if (settings.out.empty()) throw Error("fmp suite make: --out is required");
  if (!settings.from_existing && settings.per_family < 1) {
    throw Error("--per-family must be >= 1, got " + std::to_string(settings.per_family));
  }
  nlohmann::json js{{"name", settings.name},
                    {"per_family", settings.per_family},
                    {"seed", settings.seed},
                    {"families", settings.families},
                    {"problems_per_scene", settings.problems_per_scene},
                    {"from_existing", settings.from_existing},
                    {"split", settings.split},
                    {"points", settings.scene.points},
                    {"cloud", settings.scene.cloud},
                    {"robot", robot.name()}};
  std::vector<int64_t> members;
  if (!settings.from_existing) {
    if (settings.problems_per_scene < 1) throw Error("--problems-per-scene must be >= 1");
    for (const std::string& family : settings.families) {
      const std::string spec =
          (std::filesystem::path(settings.specs_dir) / (family + ".json")).string();
      if (!std::filesystem::exists(spec))
        throw Error(spec + ": no held-out spec for family '" + family + "'");
      generator::GenerateSettings g;
      g.spec_path = spec;
      g.out = settings.out;
      g.seed = settings.seed;
      g.split = "heldout";
      g.problems_per_scene = settings.problems_per_scene;
      g.problems.count = settings.problems_per_scene;
      g.scene = settings.scene;
      g.scenes =
          (settings.per_family + settings.problems_per_scene - 1) / settings.problems_per_scene;
      g.skip_barren_scenes = false;
      std::vector<int64_t> ids;
      int seed_attempt = 0;
      nlohmann::json seeds_used = nlohmann::json::array({g.seed});
      for (int round = 0; round < 20; ++round) {
        try {
          generator::generateShard(g, robot);  // resumes: scenes already there are skipped
        } catch (const Error& e) {
          // A scene that yields no problem stops the shard; go on with a derived seed (still
          // deterministic: the same settings always take the same detours).
          // After four detours (large suites meet barren scenes often) barren scenes are skipped
          // instead; suites that never needed that are the same as before.
          if (g.skip_barren_scenes) throw;
          if (++seed_attempt > 4) {
            spdlog::warn("{}: {}; from now on scenes without a valid problem are skipped", family,
                         e.what());
            g.skip_barren_scenes = true;
            js["barren_scenes_skipped"][family] = true;
          } else {
            spdlog::warn("{}: {}; continuing with derived seed attempt {}", family, e.what(),
                         seed_attempt);
            g.seed = deriveSeed(settings.seed, {static_cast<uint64_t>(seed_attempt)});
            g.scenes = (settings.per_family + settings.problems_per_scene - 1) /
                       settings.problems_per_scene;
            seeds_used.push_back(g.seed);
          }
        }
        db::Database db = db::Database::open(settings.out);
        ids = generatedProblems(db, family);
        if (progress) progress(family, static_cast<int>(ids.size()), settings.per_family);
        if (static_cast<int>(ids.size()) >= settings.per_family) break;
        // Some scenes gave fewer problems than asked (or none): add scenes (new indices, new
        // seeds) at the yield seen so far.
        const int missing = settings.per_family - static_cast<int>(ids.size());
        const double yield = std::max(0.5, static_cast<double>(ids.size()) / std::max(1, g.scenes));
        g.scenes += static_cast<int>(std::ceil(missing / yield)) + 1;
      }
      if (static_cast<int>(ids.size()) < settings.per_family) {
        throw Error(spec + ": only " + std::to_string(ids.size()) + " problems after " +
                    std::to_string(g.scenes) + " scenes, wanted " +
                    std::to_string(settings.per_family));
      }
      members.insert(members.end(), ids.begin(), ids.begin() + settings.per_family);
      js["generation_seeds"][family] = seeds_used;
    }
  }
  db::Database db = db::Database::open(settings.out);
  if (settings.from_existing) {
    db::Statement st = db.prepare("SELECT id, family FROM problems WHERE split = ?1 ORDER BY id");
    st.bind(1, settings.split);
    std::map<std::string, int> count;
    while (st.step()) {
      const std::string family = st.columnText(1);
      if (!settings.families.empty() &&
          std::find(settings.families.begin(), settings.families.end(), family) ==
              settings.families.end()) {
        continue;
      }
      if (settings.per_family > 0 && count[family] >= settings.per_family) continue;
      ++count[family];
      members.push_back(st.columnInt64(0));
    }
    if (members.empty()) {
      throw Error(settings.out + ": no " + settings.split +
                  " problems of the requested families to make suite '" + settings.name + "' from");
    }
    // Family order as in Table I, then alphabetical; id order within a family.
    std::map<int64_t, std::string> family_of;
    db::Statement f = db.prepare("SELECT id, family FROM problems WHERE split = ?1");
    f.bind(1, settings.split);
    while (f.step()) family_of[f.columnInt64(0)] = f.columnText(1);
    const auto rank = [&](const std::string& fam) {
      const auto& h = heldoutFamilies();
      const auto it = std::find(h.begin(), h.end(), fam);
      return std::make_pair(static_cast<int>(it - h.begin()), fam);
    };
    std::stable_sort(members.begin(), members.end(),
                     [&](int64_t a, int64_t b) { return rank(family_of[a]) < rank(family_of[b]); });
  }

  const std::string hash = hashProblems(db, members);
  {
    db::Statement st = db.prepare("SELECT id, hash FROM suites WHERE name = ?1 ORDER BY id");
    st.bind(1, settings.name);
    if (st.step()) {
      const int64_t id = st.columnInt64(0);
      const std::string old = st.columnText(1);
      if (old != hash) {
        throw Error(settings.out + ": suite '" + settings.name + "' already exists with hash " +
                    old + " and these settings give " + hash +
                    "; a suite is immutable once made: choose another --name or --out");
      }
      SuiteInfo existing = readSuite(db, id);
      verifySuite(db, existing);
      return existing;
    }
  }
  std::map<std::string, int> families;
  {
    db::Statement fam = db.prepare("SELECT family FROM problems WHERE id = ?1");
    for (int64_t id : members) {
      fam.reset();
      fam.bind(1, id);
      if (fam.step()) ++families[fam.columnText(0)];
    }
  }
  const int64_t run_id = db::beginRun(
      db, {"suite", static_cast<int64_t>(settings.seed & 0x7FFFFFFFFFFFFFFFULL), js.dump(), ""});
  int64_t suite_id = 0;
  try {
    db::Transaction tx(db);
    db::Statement ins = db.prepare(
        "INSERT INTO suites (run_id, name, hash, problem_count, families_json, settings_json) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    ins.bind(1, run_id);
    ins.bind(2, settings.name);
    ins.bind(3, hash);
    ins.bind(4, static_cast<int64_t>(members.size()));
    ins.bind(5, nlohmann::json(families).dump());
    ins.bind(6, js.dump());
    ins.run();
    suite_id = db.lastInsertId();
    db::Statement add = db.prepare(
        "INSERT INTO suite_problems (suite_id, problem_id, position) VALUES (?1, ?2, ?3)");
    for (size_t i = 0; i < members.size(); ++i) {
      add.bind(1, suite_id);
      add.bind(2, members[i]);
      add.bind(3, static_cast<int64_t>(i));
      add.run();
    }
    tx.commit();
  } catch (...) {
    db::endRun(db, run_id, "failed");
    throw;
  }
  db::endRun(db, run_id, "done");
  SuiteInfo made = readSuite(db, suite_id);
  made.created = true;
  return made;
}

}  // namespace fmp::evaluator
