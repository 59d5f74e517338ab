// Held-out suites: fixed, hashed, immutable problem lists that every eval result names.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"
#include "fmp/db/database.h"
#include "fmp/generator/generate.h"

namespace fmp::evaluator {

/// The held-out families of the paper's Table I, in its row order.
const std::vector<std::string>& heldoutFamilies();

struct SuiteSettings {
  std::string name{"heldout-v1"};
  std::string out;      ///< suite database (created if missing)
  int per_family{100};  ///< problems per family (exactly this many)
  uint64_t seed{1};     ///< generation seed (scene seeds derive from it)
  std::vector<std::string> families = heldoutFamilies();
  std::string specs_dir;  ///< folder of <family>.json held-out specs
  int problems_per_scene{5};
  generator::SceneSettings scene;
  /// Make the suite from problems already in `out` (e.g. imported MoveIt / MotionBenchMaker
  /// problems) instead of generating: those of `split` whose family is listed (empty = all
  /// families), at most `per_family` each (0 = all), in id order.
  bool from_existing{false};
  std::string split{"heldout"};
};

/// A suite as stored in a database.
struct SuiteInfo {
  int64_t id{0};
  std::string name;
  std::string hash;  ///< "fnv1a64:<hex>" of the member problems' contents, in order
  int problem_count{0};
  std::map<std::string, int> families;  ///< problems per family
  bool created{false};                  ///< made by this call (false: it already existed)
};

/// (family, problems so far, problems wanted).
using SuiteProgress = std::function<void(const std::string&, int, int)>;

/// Makes the suite: generates each family's problems from `specs_dir/<family>.json` (split
/// heldout, resumable, deterministic in `seed`) and records the suite row and its members in
/// one transaction. A suite of that name that already exists with the same hash is returned
/// unchanged (`created` false); with another hash it is refused: suites are immutable.
SuiteInfo makeSuite(const SuiteSettings& settings, const RobotModel& robot,
                    const SuiteProgress& progress = nullptr);

/// Hash of a suite's members as stored now (family, robot URDF hash, start, goal, goal pose,
/// the scene's base pose, obstacles and point cloud), independent of row ids, so copies of a
/// suite in other files hash the same.
std::string computeSuiteHash(db::Database& db, int64_t suite_id);
/// The same hash for an ordered list of problem ids (what a suite of them would hash to).
std::string hashProblems(db::Database& db, const std::vector<int64_t>& problem_ids);

/// The suite named `name_or_hash` (a name or a hash); "" picks the only suite in the file.
/// Throws fmp::Error listing the suites there when it is absent or ambiguous.
SuiteInfo findSuite(db::Database& db, const std::string& name_or_hash);

/// Recomputes the hash and throws fmp::Error when it differs from the recorded one.
void verifySuite(db::Database& db, const SuiteInfo& suite);

/// One member of a suite, as the evaluator loads it.
struct SuiteTask {
  int64_t problem_id{0};
  int64_t scene_id{0};
  int position{0};
  std::string family;
};

/// The suite's members in position order.
std::vector<SuiteTask> suiteTasks(db::Database& db, int64_t suite_id);

}  // namespace fmp::evaluator
