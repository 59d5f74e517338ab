// Tests of fmp::db array blobs: exact little-endian round trips and rejected shapes.
#include "fmp/db/blob.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "fixtures.h"
#include "fmp/core/error.h"
#include "fmp/db/database.h"

namespace fmp::db {
namespace {

using test::errorMessage;
using test::hasSubstr;

TEST(BlobTest, F64MatrixIsRowMajorLittleEndianAndRoundTripsExactly) {
  Eigen::MatrixXd m(2, 3);
  m << 1.0, -0.0, 3.141592653589793, std::numeric_limits<double>::denorm_min(), 1e308, -123.456;
  const Array dut = encodeF64Matrix(m);
  EXPECT_EQ(dut.dtype, DType::Float64);
  EXPECT_EQ(dut.shape, (std::vector<int64_t>{2, 3}));
  ASSERT_EQ(dut.bytes.size(), 48u);
  // 1.0 is 0x3FF0000000000000; little-endian puts the 0x3F byte last.
  EXPECT_EQ(std::vector<uint8_t>(dut.bytes.begin(), dut.bytes.begin() + 8),
            (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0xF0, 0x3F}));
  // Row-major: the second element is m(0, 1) = -0.0 (sign bit only), not m(1, 0).
  EXPECT_EQ(std::vector<uint8_t>(dut.bytes.begin() + 8, dut.bytes.begin() + 16),
            (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 0x80}));
  EXPECT_EQ(shapeToJson(dut.shape), "[2,3]");

  const Eigen::MatrixXd back = decodeF64Matrix(dut.bytes, "[2,3]", "trajectories.waypoints");
  ASSERT_EQ(back.rows(), 2);
  ASSERT_EQ(back.cols(), 3);
  for (Eigen::Index r = 0; r < 2; ++r) {
    for (Eigen::Index c = 0; c < 3; ++c) {
      EXPECT_EQ(std::memcmp(&back(r, c), &m(r, c), sizeof(double)), 0) << r << "," << c;
    }
  }
  EXPECT_TRUE(std::signbit(back(0, 1)));
}

TEST(BlobTest, F64VectorRoundTripsExactly) {
  Eigen::VectorXd q(6);
  q << 0.1, -0.2, 0.3, 1.0 / 3.0, -3.141592653589793, 2.5e-300;
  const Array dut = encodeF64Vector(q);
  EXPECT_EQ(shapeToJson(dut.shape), "[6]");
  ASSERT_EQ(dut.bytes.size(), 48u);
  const Eigen::VectorXd back = decodeF64Vector(dut.bytes, "[6]", "problems.start");
  ASSERT_EQ(back.size(), 6);
  for (Eigen::Index i = 0; i < 6; ++i) EXPECT_EQ(back[i], q[i]) << i;
  // A vector is 1-D: a [6,1] shape is not accepted for it.
  EXPECT_EQ(errorMessage([&] { decodeF64Vector(dut.bytes, "[6,1]", "problems.start"); }),
            "problems.start: expected shape [*], got [6,1]");
}

TEST(BlobTest, PoseRoundTripsAndChecksTheLastRow) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  pose.pretranslate(Eigen::Vector3d(0.4, -0.1, 0.25));
  const Array dut = encodePose(pose);
  EXPECT_EQ(shapeToJson(dut.shape), "[4,4]");
  ASSERT_EQ(dut.bytes.size(), 128u);
  const Eigen::Isometry3d back = decodePose(dut.bytes, "[4,4]", "problems.goal_pose");
  EXPECT_TRUE(back.matrix() == pose.matrix());
  // Row-major: bytes 24..32 hold element (0, 3), the x translation.
  double x = 0.0;
  std::memcpy(&x, dut.bytes.data() + 24, sizeof x);
  EXPECT_EQ(x, 0.4);

  std::vector<uint8_t> broken = dut.bytes;
  const double two = 2.0;
  std::memcpy(broken.data() + 15 * 8, &two, sizeof two);  // element (3, 3)
  EXPECT_TRUE(hasSubstr(errorMessage([&] { decodePose(broken, "[4,4]", "scenes.base_pose"); }),
                        "scenes.base_pose: last row of a pose must be [0,0,0,1]"));
}

TEST(BlobTest, F32PointCloudRoundTripsExactly) {
  const std::vector<Eigen::Vector3f> points = {
      {0.0f, 0.5f, -0.25f}, {1e-7f, 3.4e38f, -1.0f}, {0.1f, 0.2f, 0.3f}, {7.0f, 8.0f, 9.0f}};
  const Array dut = encodeF32Points(points);
  EXPECT_EQ(dut.dtype, DType::Float32);
  EXPECT_EQ(shapeToJson(dut.shape), "[4,3]");
  ASSERT_EQ(dut.bytes.size(), 48u);
  // 0.5f is 0x3F000000: bytes 00 00 00 3F, the second float of the first point.
  EXPECT_EQ(std::vector<uint8_t>(dut.bytes.begin() + 4, dut.bytes.begin() + 8),
            (std::vector<uint8_t>{0, 0, 0, 0x3F}));
  const std::vector<Eigen::Vector3f> back = decodeF32Points(dut.bytes, "[4,3]", "scenes.points");
  ASSERT_EQ(back.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) EXPECT_TRUE(back[i] == points[i]) << i;
}

TEST(BlobTest, I32FacesAndGenericArraysRoundTrip) {
  const std::vector<Eigen::Vector3i> faces = {{0, 1, 2}, {2, 3, -1}, {2147483647, 0, 5}};
  const Array dut = encodeI32Faces(faces);
  EXPECT_EQ(dut.dtype, DType::Int32);
  ASSERT_EQ(dut.bytes.size(), 36u);
  EXPECT_EQ(std::vector<uint8_t>(dut.bytes.begin() + 20, dut.bytes.begin() + 24),
            (std::vector<uint8_t>{0xFF, 0xFF, 0xFF, 0xFF}));  // -1
  const std::vector<Eigen::Vector3i> back = decodeI32Faces(dut.bytes, "[3,3]", "scenes.mesh_faces");
  ASSERT_EQ(back.size(), 3u);
  for (size_t i = 0; i < faces.size(); ++i) EXPECT_TRUE(back[i] == faces[i]) << i;

  const Array cube = encodeF32({1, 2, 3, 4, 5, 6, 7, 8}, {2, 2, 2});
  const Array read = makeArray(DType::Float32, cube.bytes, "[2,2,2]", "x");
  EXPECT_EQ(toF32(read, "x"), (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(toI32(encodeI32({-5, 6}, {2}), "y"), (std::vector<int32_t>{-5, 6}));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { toF64(read, "x"); }),
                        "x: expected a float64 array, got float32"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          encodeF32({1, 2, 3}, {2, 2});
                        }),
                        "shape [2,2] does not hold 3 values"));
}

TEST(BlobTest, EmptyArraysRoundTrip) {
  const Array dut = encodeF32Points({});
  EXPECT_EQ(shapeToJson(dut.shape), "[0,3]");
  EXPECT_TRUE(dut.bytes.empty());
  EXPECT_TRUE(decodeF32Points(dut.bytes, "[0,3]", "scenes.points").empty());
  EXPECT_EQ(decodeF64Matrix({}, "[0,6]", "trajectories.waypoints").cols(), 6);
}

TEST(BlobTest, CorruptedShapesAreRejectedNamingTheColumn) {
  const std::vector<Eigen::Vector3f> cloud(4096, Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  const Array points = encodeF32Points(cloud);
  ASSERT_EQ(points.bytes.size(), 4096u * 12u);
  EXPECT_EQ(errorMessage([&] { decodeF32Points(points.bytes, "[4097,3]", "scenes.points"); }),
            "scenes.points: blob has 49152 bytes but shape [4097,3] of float32 needs 49164");
  EXPECT_EQ(errorMessage([&] { decodeF32Points(points.bytes, "[3,4096]", "scenes.points"); }),
            "scenes.points: expected shape [*,3], got [3,4096]");
  EXPECT_EQ(errorMessage([&] { decodeF32Points(points.bytes, "[4096,", "scenes.points"); }),
            "scenes.points: shape must be a JSON array of non-negative integers, got '[4096,'");
  EXPECT_EQ(errorMessage([&] { decodeF32Points(points.bytes, "[-4096,-3]", "scenes.points"); }),
            "scenes.points: shape must be a JSON array of non-negative integers, got "
            "'[-4096,-3]'");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { shapeFromJson("[4096,3.5]", "scenes.points"); }),
                        "got '[4096,3.5]'"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { shapeFromJson("{\"n\":3}", "c"); }), "c: shape"));
  EXPECT_EQ(errorMessage([&] { shapeFromJson("[4294967296,4294967296,4294967296]", "c"); }),
            "c: shape [4294967296,4294967296,4294967296] spans more than a blob can hold (its "
            "nonzero dimensions need over 2147483647 bytes)");
  // No elements, but a dimension no blob could fill: Eigen's copy walked its 2e16 columns (an
  // input of fuzz/blob_fuzz that ran past the 10 s limit). An empty trajectory is still fine.
  EXPECT_EQ(
      errorMessage([&] { decodeF64Matrix({}, "[0,20222222222222220]", "trajectories.path"); }),
      "trajectories.path: shape [0,20222222222222220] spans more than a blob can hold (its "
      "nonzero dimensions need over 2147483647 bytes)");
  EXPECT_EQ(errorMessage([&] { makeArray(DType::Float64, {}, "[0,268435456]", "c"); }),
            "c: shape [0,268435456] spans more than a blob can hold (its nonzero dimensions need "
            "over 2147483647 bytes at 8 bytes each)");
  EXPECT_EQ(decodeF64Matrix({}, "[0,6]", "trajectories.path").cols(), 6);
  // Within the span, an empty matrix with 2e8 columns costs nothing (its copy took 1-4 s).
  EXPECT_EQ(decodeF64Matrix({}, "[0,222222220]", "trajectories.path").cols(), 222222220);
  EXPECT_EQ(makeArray(DType::Int32, {}, "[0,268435456]", "c").elementCount(), 0);
  // Truncated bytes with the right shape text.
  std::vector<uint8_t> truncated = points.bytes;
  truncated.pop_back();
  EXPECT_TRUE(
      hasSubstr(errorMessage([&] { decodeF32Points(truncated, "[4096,3]", "scenes.points"); }),
                "scenes.points: blob has 49151 bytes but shape [4096,3] of float32 needs 49152"));
  EXPECT_EQ(shapeFromJson(" [ 4096 , 3 ] ", "scenes.points"), (std::vector<int64_t>{4096, 3}));
}

TEST(BlobTest, ArraysRoundTripThroughTheDatabase) {
  test::TempDir dir;
  Database db = Database::open(dir.file("a.db"));
  const int64_t run = test::insertRun(db);
  const std::vector<Eigen::Vector3f> cloud = {{0.25f, -0.5f, 1.0f}, {0.1f, 0.2f, 0.3f}};
  Statement insert = db.prepare(
      "INSERT INTO scenes (run_id, family, base_pose, points, points_shape) "
      "VALUES (?1, 'bins', ?2, ?3, ?4)");
  insert.bind(1, run);
  insert.bind(2, encodePose(Eigen::Isometry3d::Identity()).bytes);
  bindArray(insert, 3, 4, encodeF32Points(cloud));
  insert.run();

  Statement select = db.prepare("SELECT points, points_shape, base_pose FROM scenes");
  ASSERT_TRUE(select.step());
  EXPECT_EQ(select.columnText(1), "[2,3]");
  const Array stored = columnArray(select, 0, 1, DType::Float32, "scenes.points");
  const std::vector<float> flat = toF32(stored, "scenes.points");
  EXPECT_EQ(flat, (std::vector<float>{0.25f, -0.5f, 1.0f, 0.1f, 0.2f, 0.3f}));
  EXPECT_TRUE(decodePose(select.columnBlob(2), "[4,4]", "scenes.base_pose").matrix() ==
              Eigen::Matrix4d::Identity());
}

}  // namespace
}  // namespace fmp::db
