// Suites: stable content hash, deterministic generation, immutability enforced.
#include "fmp/evaluator/suite.h"

#include <gtest/gtest.h>

#include "fixtures.h"
#include "fmp/core/error.h"

namespace fmp::evaluator {
namespace {

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(SuiteTest, HashIsStableAcrossFilesAndIdsAndChangesWithContent) {
  test::TempDir dir;
  const SuiteInfo a = test::makeSyntheticSuite(dir.file("a.db"));
  EXPECT_TRUE(a.created);
  EXPECT_EQ(a.problem_count, 4);
  EXPECT_EQ(a.families.at("tabletop"), 2);
  EXPECT_EQ(a.families.at("box"), 2);
  EXPECT_EQ(a.hash.rfind("fnv1a64:", 0), 0u);
  // The same content in another file, with other row ids (a padding run first), hashes the same.
  const std::string other = dir.file("b.db");
  {
    db::Database db = db::Database::open(other);
    db::beginRun(db, {"pad", std::nullopt, "{}", ""});
  }
  const SuiteInfo b = test::makeSyntheticSuite(other);
  EXPECT_EQ(b.hash, a.hash);
  // Fewer problems, another hash; making the same name again is a no-op returning the suite.
  const SuiteInfo c = test::makeSyntheticSuite(dir.file("c.db"), 1);
  EXPECT_NE(c.hash, a.hash);
  {
    SuiteSettings s;
    s.name = "tiny";
    s.out = dir.file("a.db");
    s.from_existing = true;
    s.per_family = 2;
    s.families.clear();
    const SuiteInfo again = makeSuite(s, test::ur5e());
    EXPECT_FALSE(again.created);
    EXPECT_EQ(again.hash, a.hash);
    // Same name, other content: refused.
    s.per_family = 1;
    EXPECT_NE(messageOf([&] { makeSuite(s, test::ur5e()); }).find("a suite is immutable once made"),
              std::string::npos);
  }
}

TEST(SuiteTest, HashIsTheSameWhetherTheRobotsUrdfHashIsPrefixedOrBare) {
  // A suite made before schema v9 hashed the bare URDF hash; v9 prefixes the robots rows in
  // place, and the suite must still verify (and keep its hash, which eval runs are keyed on).
  test::TempDir dir;
  const std::string path = dir.file("a.db");
  const SuiteInfo a = test::makeSyntheticSuite(path);
  db::Database db = db::Database::open(path);
  db::Statement prefixed = db.prepare(
      "SELECT count(*), sum(urdf_hash LIKE 'fnv1a64:%' AND length(urdf_hash) = 24) FROM robots");
  ASSERT_TRUE(prefixed.step());
  EXPECT_GT(prefixed.columnInt64(0), 0);
  EXPECT_EQ(prefixed.columnInt64(1), prefixed.columnInt64(0));
  EXPECT_NO_THROW(verifySuite(db, a));
  db.exec("UPDATE robots SET urdf_hash = substr(urdf_hash, 9)");
  EXPECT_EQ(computeSuiteHash(db, a.id), a.hash);
  // The URDF hash does count: another robot's hash gives another suite hash.
  db.exec("UPDATE robots SET urdf_hash = 'fnv1a64:0000000000000000'");
  EXPECT_NE(computeSuiteHash(db, a.id), a.hash);
}

TEST(SuiteTest, SuiteRowsCannotBeChangedAndTamperingIsDetected) {
  test::TempDir dir;
  const std::string path = dir.file("s.db");
  const SuiteInfo s = test::makeSyntheticSuite(path);
  db::Database db = db::Database::open(path);
  const std::vector<SuiteTask> tasks = suiteTasks(db, s.id);
  ASSERT_EQ(tasks.size(), 4u);
  EXPECT_EQ(tasks[0].family, "tabletop");  // Table I order
  EXPECT_EQ(tasks[3].family, "box");
  const std::string id = std::to_string(tasks[0].problem_id);
  EXPECT_NE(messageOf([&] {
              db.exec("UPDATE problems SET goal = start WHERE id = " + id);
            }).find("immutable"),
            std::string::npos);
  EXPECT_NE(messageOf([&] {
              db.exec("DELETE FROM suite_problems WHERE suite_id = " + std::to_string(s.id));
            }).find("immutable"),
            std::string::npos);
  EXPECT_NO_THROW(verifySuite(db, findSuite(db, "tiny")));
  // Someone drops the guard and edits a member: the recorded hash no longer matches.
  db.exec("DROP TRIGGER suite_problem_rows_immutable_update");
  db.exec("UPDATE problems SET goal = start, goal_shape = start_shape WHERE id = " + id);
  EXPECT_NE(messageOf([&] {
              verifySuite(db, findSuite(db, s.hash));
            }).find("was modified after it was made"),
            std::string::npos);
  EXPECT_NE(messageOf([&] { findSuite(db, "nope"); }).find("no suite named 'nope'"),
            std::string::npos);
}

TEST(SuiteTest, GeneratedHeldoutSuiteIsDeterministic) {
  test::TempDir dir;
  SuiteSettings s;
  s.name = "heldout-mini";
  s.per_family = 2;
  s.problems_per_scene = 2;
  s.families = {"bins"};
  s.specs_dir = std::string(FMP_SOURCE_DIR) + "/scenes/heldout";
  s.scene.points = 256;
  s.seed = 3;
  s.out = dir.file("one.db");
  const SuiteInfo one = makeSuite(s, test::ur5e());
  s.out = dir.file("two.db");
  const SuiteInfo two = makeSuite(s, test::ur5e());
  EXPECT_EQ(one.problem_count, 2);
  EXPECT_EQ(one.families.at("bins"), 2);
  EXPECT_EQ(one.hash, two.hash);
  s.out = dir.file("three.db");
  s.seed = 4;
  EXPECT_NE(makeSuite(s, test::ur5e()).hash, one.hash);
  // Re-running the make on an existing suite file resumes nothing and changes nothing.
  s.out = dir.file("one.db");
  s.seed = 3;
  const SuiteInfo again = makeSuite(s, test::ur5e());
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.hash, one.hash);
}

}  // namespace
}  // namespace fmp::evaluator
