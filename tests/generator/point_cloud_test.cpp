// Point clouds: area-weighted surface samples and ray-cast depth views, exact geometry checks.
#include "fmp/generator/point_cloud.h"

#include <gtest/gtest.h>

#include "fmp/core/error.h"
#include "fmp/core/tessellate.h"

namespace fmp::generator {
namespace {

Obstacle box(const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = centre;
  return {"box", Box{size}, pose};
}

TEST(PointCloud, SurfaceSamplesLieOnTheSurfaceInProportionToArea) {
  // A 2 x 1 x 1 box: the two 1 x 1 end faces hold 2 / 10 of the area.
  const TriangleMesh mesh = obstaclesMesh({box(Eigen::Vector3d(2, 1, 1), Eigen::Vector3d::Zero())});
  const std::vector<Eigen::Vector3f> points = sampleSurface(mesh, 20000, 3);
  ASSERT_EQ(points.size(), 20000u);
  int on_ends = 0;
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3f a = p.cwiseAbs();
    const bool on_surface = std::abs(a.x() - 1) < 1e-6 || std::abs(a.y() - 0.5f) < 1e-6 ||
                            std::abs(a.z() - 0.5f) < 1e-6;
    EXPECT_TRUE(on_surface) << p.transpose();
    EXPECT_LE(a.x(), 1.0f + 1e-6f);
    on_ends += std::abs(a.x() - 1) < 1e-6;
  }
  EXPECT_NEAR(on_ends / 20000.0, 0.2, 0.015);
  EXPECT_EQ(sampleSurface(mesh, 100, 3), sampleSurface(mesh, 100, 3));
  EXPECT_NE(sampleSurface(mesh, 100, 3), sampleSurface(mesh, 100, 4));
  EXPECT_THROW(sampleSurface(TriangleMesh{}, 10, 1), Error);
}

TEST(PointCloud, DepthCameraSeesOnlyTheVisibleFace) {
  // A cube centred at x = 2 seen from the origin along +x: only its x = 1.5 face is visible.
  const TriangleMesh mesh =
      obstaclesMesh({box(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(2, 0, 0))});
  DepthCamera camera;
  camera.base_T_camera = lookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0));
  camera.width = 64;
  camera.height = 48;
  const std::vector<Eigen::Vector3f> points = renderDepthPoints(mesh, camera, 1000, 1);
  ASSERT_EQ(points.size(), 1000u);
  for (const Eigen::Vector3f& p : points) {
    EXPECT_NEAR(p.x(), 1.5f, 1e-5f);
    EXPECT_LE(std::abs(p.y()), 0.5f + 1e-5f);
  }
  // Looking away: nothing is hit.
  camera.base_T_camera = lookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(-1, 0, 0));
  EXPECT_TRUE(renderDepthPoints(mesh, camera, 1000, 1).empty());
}

TEST(PointCloud, TessellatedPrimitivesAreClosedWithTheRightExtent) {
  for (const Shape& shape :
       {Shape{Sphere{0.3}}, Shape{Capsule{0.1, 0.4}}, Shape{Cylinder{0.2, 0.5}}}) {
    const TriangleMesh m = tessellate(shape, 24);
    double zmax = -1;
    for (const Eigen::Vector3d& v : m.vertices) zmax = std::max(zmax, v.z());
    const double expected = std::holds_alternative<Sphere>(shape)    ? 0.3
                            : std::holds_alternative<Capsule>(shape) ? 0.3
                                                                     : 0.25;
    EXPECT_NEAR(zmax, expected, 1e-12) << shapeKind(shape);
    // Every edge used exactly twice (closed, consistently oriented) — count directed edges.
    std::map<std::pair<int, int>, int> edges;
    for (const Eigen::Vector3i& f : m.faces) {
      for (int k = 0; k < 3; ++k) ++edges[{f[k], f[(k + 1) % 3]}];
    }
    for (const auto& [e, n] : edges) {
      EXPECT_EQ(n, 1) << shapeKind(shape);
      EXPECT_EQ(edges.count({e.second, e.first}), 1u) << shapeKind(shape);
    }
  }
}

}  // namespace
}  // namespace fmp::generator
