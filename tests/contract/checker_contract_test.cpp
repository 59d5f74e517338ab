// The promises of CollisionChecker (core/include/fmp/core/collision_checker.h), run against
// every implementation: Bullet's CollisionWorld (exact), the sphere model's SphereChecker
// (conservative: what it calls free is free) and the ScreenedChecker (the sphere model first,
// Bullet on what it flags: Bullet's booleans). Bullet on the same scene is the reference.
#include <gtest/gtest.h>

#include <memory>
#include <set>

#include "common/fixtures.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/rng.h"
#include "fmp/core/sphere_checker.h"

namespace fmp {
namespace {

using fmp::test::ur5e;

struct BulletKind {
  static constexpr bool kExact = true;
  static std::unique_ptr<CollisionChecker> make() {
    return std::make_unique<CollisionWorld>(ur5e());
  }
};
struct SpheresKind {
  static constexpr bool kExact = false;
  static std::unique_ptr<CollisionChecker> make() {
    return std::make_unique<SphereChecker>(ur5e());
  }
};
struct ScreenedKind {
  static constexpr bool kExact = true;  // booleans; distances are Bullet's below the threshold
  static std::unique_ptr<CollisionChecker> make() {
    return std::make_unique<ScreenedChecker>(ur5e());
  }
};

/// Three primitives in the arm's reach: about half of the random configurations touch one.
std::vector<Obstacle> scene() {
  Eigen::Isometry3d box = Eigen::Isometry3d::Identity(), pole = box, ball = box;
  box.translation() = Eigen::Vector3d(0.45, 0.0, 0.25);
  pole.translation() = Eigen::Vector3d(-0.35, 0.3, 0.4);
  ball.translation() = Eigen::Vector3d(0.0, -0.45, 0.55);
  return {{"box", Box{Eigen::Vector3d(0.3, 0.3, 0.3)}, box},
          {"pole", Cylinder{0.08, 0.8}, pole},
          {"ball", Sphere{0.12}, ball}};
}

std::vector<Eigen::VectorXd> configurations(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::VectorXd> q;
  for (int i = 0; i < n; ++i) q.push_back(ur5e().randomConfiguration(rng));
  return q;
}

template <class Kind>
class CheckerContract : public ::testing::Test {
 protected:
  CheckerContract() : checker_(Kind::make()), bullet_(ur5e()) {
    checker_->setObstacles(scene());
    bullet_.setObstacles(scene());
  }
  std::unique_ptr<CollisionChecker> checker_;
  CollisionWorld bullet_;
};

using Kinds = ::testing::Types<BulletKind, SpheresKind, ScreenedKind>;
TYPED_TEST_SUITE(CheckerContract, Kinds);

TYPED_TEST(CheckerContract, CollisionVerdictsAreBulletsOrConservative) {
  int hits = 0, flagged_free = 0;
  for (const Eigen::VectorXd& q : configurations(600, 11)) {
    const bool truth = this->bullet_.inCollision(q), mine = this->checker_->inCollision(q);
    const bool self_truth = this->bullet_.inSelfCollision(q),
               self_mine = this->checker_->inSelfCollision(q);
    hits += truth;
    if (TypeParam::kExact) {
      EXPECT_EQ(mine, truth);
      EXPECT_EQ(self_mine, self_truth);
    } else {
      if (truth) EXPECT_TRUE(mine) << "a collision called free";
      if (self_truth) EXPECT_TRUE(self_mine) << "a self collision called free";
      flagged_free += mine && !truth;
    }
  }
  EXPECT_GT(hits, 100);  // the scene is not trivially free
  EXPECT_LT(hits, 550);
  if (!TypeParam::kExact) EXPECT_LT(flagged_free, 120) << "conservative, not everything";
}

TYPED_TEST(CheckerContract, SceneDistanceIsExactOrALowerBoundAndHonoursTheThreshold) {
  const double threshold = 0.1;
  int below = 0;
  for (const Eigen::VectorXd& q : configurations(300, 12)) {
    const SignedDistance truth = this->bullet_.sceneDistance(q, threshold);
    const SignedDistance mine = this->checker_->sceneDistance(q, threshold);
    if (mine.beyond_threshold) {
      EXPECT_DOUBLE_EQ(mine.distance_m, threshold);
      EXPECT_TRUE(truth.beyond_threshold || truth.distance_m > threshold - 1e-4)
          << "beyond the threshold for the checker, " << truth.distance_m << " m for Bullet";
      continue;
    }
    ++below;
    EXPECT_LT(mine.distance_m, threshold);
    if (TypeParam::kExact) {
      ASSERT_FALSE(truth.beyond_threshold);
      EXPECT_NEAR(mine.distance_m, truth.distance_m, 1e-4);
    } else {
      // Clear of the scene, the spheres (which contain the links) are no farther from it than
      // the links; in contact both are. (Depths are not comparable: the sphere model's is a
      // per-sphere depth, Bullet's an estimate of the separating translation.)
      const double true_d = truth.beyond_threshold ? threshold : truth.distance_m;
      if (true_d >= 0)
        EXPECT_LE(mine.distance_m, true_d + 1e-6) << "farther than the links themselves";
      else
        EXPECT_LE(mine.distance_m, 1e-9) << "Bullet finds contact, the spheres do not";
    }
  }
  EXPECT_GT(below, 50);
}

TYPED_TEST(CheckerContract, NearPairsAreThoseUnderTheThresholdSelfPairsOnceInOrder) {
  const double threshold = 0.05;
  for (const Eigen::VectorXd& q : configurations(100, 13)) {
    const std::vector<Proximity> pairs = this->checker_->nearPairs(q, threshold, true);
    std::set<std::pair<int, int>> self;
    double nearest_scene = threshold;
    for (const Proximity& p : pairs) {
      EXPECT_LT(p.distance_m, threshold);
      EXPECT_GE(p.link, 0);
      if (p.obstacle < 0) {
        EXPECT_LT(p.link, p.other_link) << "self pairs once, link < other_link";
        EXPECT_TRUE(self.insert({p.link, p.other_link}).second) << "a self pair twice";
      } else {
        EXPECT_LT(p.obstacle, 3);
        nearest_scene = std::min(nearest_scene, p.distance_m);
      }
    }
    // The nearest scene pair is the scene distance.
    const SignedDistance d = this->checker_->sceneDistance(q, threshold);
    EXPECT_NEAR(nearest_scene, d.distance_m, 1e-6);
    // Without self pairs, none is reported.
    for (const Proximity& p : this->checker_->nearPairs(q, threshold, false))
      EXPECT_GE(p.obstacle, 0);
  }
}

TYPED_TEST(CheckerContract, KinematicsAreThoseOfTheLastDistanceQuery) {
  const Eigen::VectorXd q = configurations(1, 14).front();
  this->checker_->sceneDistance(q, 0.1);
  KinematicsData kin(ur5e());
  forwardKinematics(ur5e(), kin, q);
  const int tip = ur5e().tipLink();
  EXPECT_TRUE(this->checker_->kinematics().base_T_link[static_cast<size_t>(tip)].isApprox(
      kin.base_T_link[static_cast<size_t>(tip)], 1e-9));
}

TYPED_TEST(CheckerContract, SegmentFreeIsEverySampleFree) {
  const std::vector<Eigen::VectorXd> q = configurations(120, 15);
  const double resolution = 0.05;
  int free_segments = 0, blocked = 0;
  for (size_t i = 0; i + 1 < q.size(); i += 2) {
    const Eigen::VectorXd& a = q[i];
    Eigen::VectorXd b = a + 0.3 * (q[i + 1] - a);  // short enough that some are free
    const int n = segmentSteps(a, b, resolution);
    bool all_free = true, truth_free = true;
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd p = segmentPoint(a, b, k, n);
      all_free = all_free && !this->checker_->inCollision(p);
      truth_free = truth_free && !this->bullet_.inCollision(p);
    }
    const bool mine = this->checker_->segmentFree(a, b, resolution);
    EXPECT_EQ(mine, all_free) << "segmentFree is its own per-sample verdicts";
    if (mine) EXPECT_TRUE(truth_free) << "a segment called free that Bullet finds blocked";
    free_segments += mine;
    blocked += !mine;
  }
  EXPECT_GT(free_segments, 3);
  EXPECT_GT(blocked, 3);
}

TYPED_TEST(CheckerContract, CheckBatchFlagsWhatInCollisionFlagsAndStopsAtTheFirst) {
  const std::vector<Eigen::VectorXd> q = configurations(200, 16);
  BatchOptions all;
  all.stop_at_first = false;
  const BatchResult r = this->checker_->checkBatch(q, all);
  ASSERT_EQ(r.checked, 200);
  ASSERT_EQ(r.flagged.size(), 200u);
  int count = 0, first = -1;
  for (size_t i = 0; i < q.size(); ++i) {
    const bool hit = this->checker_->inCollision(q[i]);
    EXPECT_EQ(static_cast<bool>(r.flagged[i]), hit) << "configuration " << i;
    count += hit;
    if (hit && first < 0) first = static_cast<int>(i);
  }
  EXPECT_EQ(r.flagged_count, count);
  EXPECT_EQ(r.first_flagged, first);
  ASSERT_GE(first, 0);
  const BatchResult early = this->checker_->checkBatch(q);  // stop_at_first
  EXPECT_EQ(early.first_flagged, first);
  EXPECT_EQ(early.checked, first + 1);
  // A clearance flags configurations nearer than it to the scene (conservatively for spheres).
  BatchOptions near;
  near.stop_at_first = false;
  near.include_self = false;
  near.clearance_m = 0.05;
  const BatchResult cleared = this->checker_->checkBatch(q, near);
  for (size_t i = 0; i < q.size(); ++i) {
    const double d = this->bullet_.sceneDistance(q[i], 0.2).distance_m;
    if (d < 0.05 - 1e-4) EXPECT_TRUE(cleared.flagged[i]) << "configuration " << i << ": " << d;
    if (TypeParam::kExact && d > 0.05 + 1e-4)
      EXPECT_FALSE(cleared.flagged[i]) << "configuration " << i << ": " << d;
  }
}

TYPED_TEST(CheckerContract, ACloneAnswersTheSameAndOwnsItsScene) {
  const std::vector<Eigen::VectorXd> q = configurations(100, 17);
  std::unique_ptr<CollisionChecker> clone = this->checker_->cloneChecker();
  EXPECT_EQ(clone->kind(), this->checker_->kind());
  EXPECT_EQ(&clone->robot(), &this->checker_->robot());
  std::vector<int> scene_hits;
  for (size_t i = 0; i < q.size(); ++i) {
    EXPECT_EQ(clone->inCollision(q[i]), this->checker_->inCollision(q[i]));
    if (this->bullet_.inCollision(q[i]) && !this->bullet_.inSelfCollision(q[i]))
      scene_hits.push_back(static_cast<int>(i));
  }
  ASSERT_FALSE(scene_hits.empty());
  // setObstacles replaces the clone's scene, not the original's.
  clone->setObstacles({});
  for (int i : scene_hits) {
    EXPECT_TRUE(this->checker_->inCollision(q[static_cast<size_t>(i)]));
    if (TypeParam::kExact) EXPECT_FALSE(clone->inCollision(q[static_cast<size_t>(i)]));
  }
}

}  // namespace
}  // namespace fmp
