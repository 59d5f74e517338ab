// Concave robot link meshes: convex pieces (HACD) instead of one hull, cached by content hash.
#include "fmp/core/convex_decomposition.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "common/fixtures.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/robot_model.h"
#include "mesh_robot.h"

namespace fmp {
namespace {

namespace fs = std::filesystem;

using fmp::test::TempDir;

/// A one-joint robot whose only link is a U-shaped gripper mesh (fingers along +z).
std::string writeGripperRobot(const fs::path& dir) {
  saveMesh(test::uShapeMesh(), (dir / "u_gripper.stl").string(), "stlb");
  const std::string path = (dir / "u_gripper.urdf").string();
  std::ofstream(path) << R"(<robot name="u_gripper">
  <link name="base"/>
  <link name="gripper"><collision><geometry><mesh filename="u_gripper.stl"/></geometry></collision></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="gripper"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
</robot>)";
  return path;
}

/// How far the point lies outside the convex piece (its farthest face plane; <= 0 inside).
double outside(const TriangleMesh& piece, const Eigen::Vector3d& p) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& f : piece.faces) {
    const Eigen::Vector3d& a = piece.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d n = (piece.vertices[static_cast<size_t>(f[1])] - a)
                                  .cross(piece.vertices[static_cast<size_t>(f[2])] - a);
    if (n.norm() > 0) worst = std::max(worst, n.normalized().dot(p - a));
  }
  return worst;
}

double outsideAll(const std::vector<TriangleMesh>& pieces, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const TriangleMesh& piece : pieces) best = std::min(best, outside(piece, p));
  return best;
}

TEST(ConvexDecomposition, UShapeVolumeAndHull) {
  const TriangleMesh u = test::uShapeMesh();
  // Palm 0.09 x 0.02 plus two fingers 0.015 x 0.06, all 0.04 deep.
  EXPECT_NEAR(meshVolume(u), (0.09 * 0.02 + 2 * 0.015 * 0.06) * 0.04, 1e-12);
  EXPECT_NEAR(meshVolume(convexHull(u)), 0.09 * 0.08 * 0.04, 1e-9);
}

TEST(ConvexDecomposition, ABoxBetweenTheFingersIsFreeWithPiecesAndCollidesWithTheHull) {
  TempDir dir;
  RobotLoadOptions pieces;
  pieces.decomposition.cache_dir = (dir.path() / "cache").string();
  RobotLoadOptions hull = pieces;
  hull.link_meshes = LinkMeshMode::Hull;
  const std::string urdf = writeGripperRobot(dir.path());
  const RobotModel with_pieces = RobotModel::fromUrdfFile(urdf, pieces);
  const RobotModel with_hull = RobotModel::fromUrdfFile(urdf, hull);

  ASSERT_EQ(with_pieces.linkMeshes().size(), 1u);
  const LinkMeshInfo& info = with_pieces.linkMeshes()[0];
  EXPECT_EQ(info.link, "gripper");
  EXPECT_TRUE(info.decomposed);
  EXPECT_GE(info.pieces, 3);  // palm and two fingers at least
  EXPECT_EQ(
      with_pieces.links()[static_cast<size_t>(with_pieces.linkIndex("gripper"))].collision.size(),
      static_cast<size_t>(info.pieces));
  EXPECT_FALSE(with_hull.linkMeshes()[0].decomposed);
  EXPECT_EQ(with_hull.links()[static_cast<size_t>(with_hull.linkIndex("gripper"))].collision.size(),
            1u);

  // A 2 cm cube in the middle of the 6 cm gap, 3 cm above the palm.
  const Obstacle cube{"cube", Box{Eigen::Vector3d(0.02, 0.02, 0.02)},
                      Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.05))};
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  CollisionWorld world_pieces(with_pieces), world_hull(with_hull);
  world_pieces.setObstacles({cube});
  world_hull.setObstacles({cube});
  EXPECT_TRUE(world_hull.inCollision(q));
  EXPECT_FALSE(world_pieces.inCollision(q));
  const double gap = world_pieces.sceneDistance(q, 0.1).distance_m;
  EXPECT_GT(gap, 0.015);  // 2 cm from each finger, less HACD's concavity allowance
  EXPECT_LT(gap, 0.021);
  // Lowered into the palm, the cube collides with both models.
  Eigen::VectorXd down(1);
  down << 0.035;
  EXPECT_TRUE(world_pieces.inCollision(down));
}

TEST(ConvexDecomposition, PiecesAreComputedOnceThenReadFromTheCacheUnchanged) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  const TriangleMesh u = test::uShapeMesh();
  const ConvexDecomposition first = decomposeConvex(u, "u", s);
  const ConvexDecomposition second = decomposeConvex(u, "u", s);
  EXPECT_FALSE(first.from_cache);
  EXPECT_TRUE(second.from_cache);
  EXPECT_EQ(first.key, second.key);
  ASSERT_EQ(first.pieces.size(), second.pieces.size());
  for (size_t k = 0; k < first.pieces.size(); ++k)
    EXPECT_EQ(first.pieces[k].vertices, second.pieces[k].vertices);
  EXPECT_TRUE(fs::is_regular_file(fs::path(s.cache_dir) / "convex" / (first.key + ".json")));
  // Deterministic: without the cache, the same pieces again.
  fs::remove_all(s.cache_dir);
  const ConvexDecomposition again = decomposeConvex(u, "u", s);
  EXPECT_FALSE(again.from_cache);
  ASSERT_EQ(again.pieces.size(), first.pieces.size());
  for (size_t k = 0; k < first.pieces.size(); ++k)
    EXPECT_EQ(again.pieces[k].vertices, first.pieces[k].vertices);
  // Every piece is convex: its own hull has its volume.
  for (const TriangleMesh& p : first.pieces)
    EXPECT_NEAR(meshVolume(convexHull(p)), meshVolume(p),
                1e-3 * meshVolume(p));  // the hull computer rounds
}

TEST(ConvexDecomposition, ANearlyConvexMeshKeepsItsHull) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  const ConvexDecomposition d =
      decomposeConvex(test::noisyMesh(Box{Eigen::Vector3d(0.1, 0.05, 0.05)}, 3, 0.0005), "box", s);
  EXPECT_FALSE(d.decomposed);
  EXPECT_EQ(d.pieces.size(), 1u);
  EXPECT_THROW(linkMeshModeFromName("convex"), Error);
  try {
    linkMeshModeFromName("convex");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "link meshes: expected hull or pieces, got 'convex'");
  }
}

TEST(ConvexDecomposition,
     AFortyThousandTriangleGripperIsSimplifiedKeepsItsGapAndCoversEveryVertex) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  const TriangleMesh fine = test::subdivided(test::uShapeMesh(), 34);
  ASSERT_GE(fine.faces.size(), 40000u);
  EXPECT_NEAR(meshVolume(fine), meshVolume(test::uShapeMesh()), 1e-12);
  const ConvexDecomposition d = decomposeConvex(fine, "fine u", s);
  EXPECT_TRUE(d.decomposed);
  EXPECT_EQ(d.triangles, static_cast<int>(fine.faces.size()));
  EXPECT_LE(d.decomposed_triangles, s.max_decomposition_triangles);
  EXPECT_GT(d.gap_m, 0.025);  // 3 cm from the top of the gap to either finger
  EXPECT_GE(d.pieces.size(), 3u);
  EXPECT_LE(d.pieces.size(), static_cast<size_t>(s.max_pieces));
  // Conservative: every vertex of the 40 k-triangle mesh is inside a piece.
  double worst = -1.0;
  for (const Eigen::Vector3d& v : fine.vertices) worst = std::max(worst, outsideAll(d.pieces, v));
  EXPECT_LE(worst, 1e-9);
  // The gap stays open: the middle of it, 3 cm above the palm, is 2 cm from every piece's
  // planes less the concavity HACD allows.
  EXPECT_GT(outsideAll(d.pieces, Eigen::Vector3d(0.0, 0.0, 0.05)), 0.015);
  // The piece bound holds when asked for fewer.
  ConvexDecompositionSettings two = s;
  two.max_pieces = 2;
  EXPECT_LE(decomposeConvex(fine, "fine u", two).pieces.size(), 2u);
  // Deterministic, cache or not.
  fs::remove_all(s.cache_dir);
  const ConvexDecomposition again = decomposeConvex(fine, "fine u", s);
  ASSERT_EQ(again.pieces.size(), d.pieces.size());
  for (size_t k = 0; k < d.pieces.size(); ++k)
    EXPECT_EQ(again.pieces[k].vertices, d.pieces[k].vertices);
  EXPECT_TRUE(decomposeConvex(fine, "fine u", s).from_cache);
}

TEST(ConvexDecomposition, AFortyThousandTriangleNearlyConvexTrayStaysOneHull) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  // A 10 x 10 x 5 cm tray whose 8 cm wide top is recessed 5 mm: 8 % of its hull is empty, so
  // it passes the concave-share test, but the hull closes no gap deeper than 5 mm.
  const TriangleMesh tray = test::subdivided(test::uShapeMesh(0.10, 0.10, 0.05, 0.045, 0.01), 34);
  ASSERT_GE(tray.faces.size(), 40000u);
  const ConvexDecomposition d = decomposeConvex(tray, "tray", s);
  EXPECT_GT(d.hull_volume - d.mesh_volume, s.concave_share * d.hull_volume);
  EXPECT_GT(d.gap_m, 0.004);
  EXPECT_LT(d.gap_m, s.min_gap_m);
  EXPECT_FALSE(d.decomposed);
  EXPECT_EQ(d.pieces.size(), 1u);
  // A deeper recess (15 mm) is a gap that matters.
  const ConvexDecomposition deep = decomposeConvex(
      test::subdivided(test::uShapeMesh(0.10, 0.10, 0.05, 0.035, 0.01), 34), "deep", s);
  EXPECT_TRUE(deep.decomposed);
  EXPECT_LE(deep.pieces.size(), 4u);
}

TEST(ConvexDecomposition, AVendorSizedHullKeepsAtMostTheVertexBoundAndCoversEveryVertex) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  // A noisy 42 k-triangle cylinder (an arm link as vendors mesh it): its hull has hundreds of
  // vertices.
  const TriangleMesh link = test::withAtLeast(test::noisyMesh(Cylinder{0.05, 0.3}, 3), 40000);
  ASSERT_GE(link.faces.size(), 40000u);
  const TriangleMesh full = convexHull(link);
  ASSERT_GT(full.vertices.size(), 200u);
  const ConvexDecomposition d = decomposeConvex(link, "link", s);
  ASSERT_EQ(d.pieces.size(), 1u);
  EXPECT_LE(d.pieces[0].vertices.size(), static_cast<size_t>(s.max_vertices_per_piece));
  double worst = -1.0;
  for (const Eigen::Vector3d& v : link.vertices) worst = std::max(worst, outside(d.pieces[0], v));
  EXPECT_LE(worst, 1e-12);
  // Tight: at most 1 % more volume than the exact hull.
  EXPECT_LT(meshVolume(d.pieces[0]), 1.01 * meshVolume(full));
  EXPECT_GE(meshVolume(d.pieces[0]), meshVolume(full));
}

TEST(ConvexDecomposition, AMeshFileIsDecomposedOnceAndThenReadByItsBytesAndScale) {
  TempDir dir;
  ConvexDecompositionSettings s;
  s.cache_dir = (dir.path() / "cache").string();
  saveMesh(test::uShapeMesh(), dir.file("u.stl"), "stlb");
  const Eigen::Vector3d one = Eigen::Vector3d::Ones();
  const ConvexDecomposition first = decomposeMeshFile(dir.file("u.stl"), one, "u", s);
  const ConvexDecomposition second = decomposeMeshFile(dir.file("u.stl"), one, "u", s);
  EXPECT_FALSE(first.from_cache);
  EXPECT_TRUE(second.from_cache);
  EXPECT_TRUE(first.decomposed);
  EXPECT_EQ(first.key, second.key);
  ASSERT_EQ(first.pieces.size(), second.pieces.size());
  for (size_t k = 0; k < first.pieces.size(); ++k)
    EXPECT_EQ(first.pieces[k].vertices, second.pieces[k].vertices);
  // Another scale is another mesh; its pieces are twice as large.
  const ConvexDecomposition twice = decomposeMeshFile(dir.file("u.stl"), 2 * one, "u", s);
  EXPECT_FALSE(twice.from_cache);
  EXPECT_NEAR(twice.hull_volume, 8 * first.hull_volume, 1e-9);
  // A missing file is named.
  EXPECT_TRUE(test::hasSubstr(
      test::errorMessage([&] { decomposeMeshFile(dir.file("none.stl"), one, "u", s); }),
      "none.stl: mesh file not found"));
}

}  // namespace
}  // namespace fmp
