// Object kinds: primitive layouts, surfaces, and CGAL meshes (closed, exact volumes).
#include "fmp/generator/objects.h"

#include <gtest/gtest.h>

#include "fmp/core/error.h"
#include "fmp/core/mesh_io.h"

namespace fmp::generator {
namespace {

std::map<std::string, double> withDefaults(const std::string& kind,
                                           std::map<std::string, double> given) {
  std::map<std::string, double> params = findKind(kind)->params;
  for (const auto& [k, v] : given) params[k] = v;
  return params;
}

int surfacesNamed(const ObjectGeometry& g, const std::string& prefix) {
  int n = 0;
  for (const Surface& s : g.surfaces) n += s.name.rfind(prefix, 0) == 0;
  return n;
}

TEST(Objects, TableMeshIsTheClosedUnionOfTopAndLegs) {
  const ObjectGeometry dut = buildObject(
      "table", withDefaults("table", {{"width", 1.0}, {"depth", 0.6}, {"height", 0.7}}), "t");
  ASSERT_EQ(dut.parts.size(), 5u);
  std::string how;
  const TriangleMesh mesh = objectMesh(dut, &how);
  EXPECT_EQ(how, "union");
  EXPECT_TRUE(isClosedMesh(mesh));
  const double top = 1.0 * 0.6 * 0.04, legs = 4 * 0.05 * 0.05 * (0.7 - 0.04);
  EXPECT_NEAR(enclosedVolume(mesh), top + legs, 1e-9);
  EXPECT_NEAR(dut.max_corner.z(), 0.7, 1e-12);
  ASSERT_EQ(surfacesNamed(dut, "top"), 1);
  EXPECT_NEAR(dut.surfaces[0].object_T_surface.translation().z(), 0.7, 1e-12);
}

TEST(Objects, BinMeshIsOuterBoxMinusCavity) {
  const ObjectGeometry dut = buildObject(
      "bin",
      withDefaults("bin",
                   {{"width", 0.3}, {"depth", 0.4}, {"height", 0.2}, {"wall_thickness", 0.02}}),
      "b");
  EXPECT_EQ(dut.parts.size(), 5u);  // floor and four walls for Bullet
  std::string how;
  const TriangleMesh mesh = objectMesh(dut, &how);
  EXPECT_EQ(how, "difference");
  EXPECT_TRUE(isClosedMesh(mesh));
  EXPECT_NEAR(enclosedVolume(mesh), 0.4 * 0.3 * 0.2 - 0.36 * 0.26 * 0.18, 1e-9);
  ASSERT_EQ(surfacesNamed(dut, "floor"), 1);
  EXPECT_EQ(surfacesNamed(dut, "top"), 0);  // no lid, no top
}

TEST(Objects, ShelfHasOneSurfacePerCell) {
  const ObjectGeometry dut = buildObject(
      "shelf",
      withDefaults(
          "shelf",
          {{"width", 0.9}, {"depth", 0.35}, {"height", 1.2}, {"levels", 4}, {"dividers", 2}}),
      "s");
  EXPECT_EQ(surfacesNamed(dut, "level:"), 12);  // 4 levels x 3 cells
  EXPECT_EQ(surfacesNamed(dut, "level:3"), 3);
  for (const Surface& s : dut.surfaces) {
    if (s.name.rfind("level:", 0) == 0) {
      EXPECT_NEAR(s.headroom_m, (1.2 - 0.02) / 4 - 0.02, 1e-12);
    }
  }
  EXPECT_TRUE(isClosedMesh(objectMesh(dut)));
}

TEST(Objects, CabinetDoorSwingsOutwards) {
  const ObjectGeometry dut = buildObject(
      "cabinet",
      withDefaults("cabinet",
                   {{"width", 0.6}, {"depth", 0.4}, {"height", 0.8}, {"door_angle_deg", 90}}),
      "c");
  const Obstacle& door = dut.parts.back();
  ASSERT_EQ(door.name, "door");
  // Open at 90 degrees, the door stands in front of the cabinet (x < -depth/2) at its +y side.
  EXPECT_NEAR(door.base_T_shape.translation().x(), -0.2 - 0.3, 1e-9);
  EXPECT_NEAR(door.base_T_shape.translation().y(), 0.3 + 0.01, 1e-9);
}

TEST(Objects, DresserOffersOnlyOpenDrawers) {
  auto params =
      withDefaults("dresser", {{"width", 0.8}, {"depth", 0.45}, {"height", 0.9}, {"rows", 3}});
  params["pull_out_0"] = 0.0;
  params["pull_out_1"] = 0.25;
  params["pull_out_2"] = 0.05;
  const ObjectGeometry dut = buildObject("dresser", params, "d");
  EXPECT_EQ(surfacesNamed(dut, "floor"), 1);
}

TEST(Objects, BadParametersAreNamed) {
  try {
    buildObject(
        "bin",
        withDefaults("bin",
                     {{"width", 0.1}, {"depth", 0.1}, {"height", 0.1}, {"wall_thickness", 0.06}}),
        "spec.json: /objects/1");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spec.json: /objects/1/params/wall_thickness"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(buildObject("table", {{"width", 1.0}}, "x"), Error);
  EXPECT_THROW(buildObject("hovercraft", {}, "x"), Error);
}

}  // namespace
}  // namespace fmp::generator
