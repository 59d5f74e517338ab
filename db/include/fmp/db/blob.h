// Numeric arrays stored as little-endian blobs with a JSON shape column beside them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fmp::db {

class Statement;

/// Element type of a stored array. Always little-endian on disk, whatever the host.
enum class DType { Float32, Float64, Int32 };

/// "float32", "float64" or "int32" (also valid numpy dtype names).
const char* dtypeName(DType dtype);
/// Bytes per element: 4, 8 or 4.
size_t itemSize(DType dtype);

/// An array as stored: element type, shape (row-major, C order) and little-endian bytes.
struct Array {
  DType dtype = DType::Float64;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;

  /// Product of `shape` (1 for a 0-d array).
  int64_t elementCount() const;
};

/// The shape as compact JSON, e.g. "[4096,3]"; this is what `<column>_shape` holds.
std::string shapeToJson(const std::vector<int64_t>& shape);
/// The most bytes a SQLite blob holds (SQLITE_MAX_LENGTH's ceiling). A shape whose nonzero
/// dimensions multiply to more elements than that is refused even when another dimension is 0:
/// no blob could fill it, and code that walks its dimensions (Eigen's copy loops over the columns
/// of a 0 x 10^16 matrix) would run for hours (found by fuzz/blob_fuzz).
constexpr int64_t kMaxBlobBytes = 2147483647;

/// Parses a shape column. Throws fmp::Error naming `column` unless `json` is an array of
/// non-negative integers whose nonzero ones multiply to at most kMaxBlobBytes.
std::vector<int64_t> shapeFromJson(const std::string& json, const std::string& column);

/// Builds an Array from stored bytes and shape JSON, checking that the byte count equals
/// product(shape) * itemSize(dtype) and that the nonzero dimensions span at most kMaxBlobBytes
/// bytes; throws fmp::Error naming `column` (with both counts) otherwise.
Array makeArray(DType dtype, std::vector<uint8_t> bytes, const std::string& shape_json,
                const std::string& column);

/// float64 [rows, cols], row-major (element (r, c) at index r * cols + c).
Array encodeF64Matrix(const Eigen::MatrixXd& matrix);
/// float64 [n].
Array encodeF64Vector(const Eigen::VectorXd& vector);
/// float64 [4, 4]: the homogeneous matrix of `pose`, row-major (translation in metres).
Array encodePose(const Eigen::Isometry3d& pose);
/// float32 [N, 3], one row per point (metres).
Array encodeF32Points(const std::vector<Eigen::Vector3f>& points);
/// int32 [F, 3], one row per triangle (vertex indices).
Array encodeI32Faces(const std::vector<Eigen::Vector3i>& faces);
/// float32 with the given shape; throws fmp::Error unless product(shape) == values.size().
Array encodeF32(const std::vector<float>& values, const std::vector<int64_t>& shape);
/// int32 with the given shape; throws fmp::Error unless product(shape) == values.size().
Array encodeI32(const std::vector<int32_t>& values, const std::vector<int64_t>& shape);

/// Decoders: each checks dtype, rank and byte count and throws fmp::Error naming `column`
/// (e.g. "problems.start") with the shape and sizes it compared.
/// float64 [rows, cols] -> matrix.
Eigen::MatrixXd decodeF64Matrix(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                                const std::string& column);
/// float64 [n] -> vector.
Eigen::VectorXd decodeF64Vector(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                                const std::string& column);
/// float64 [4, 4] -> pose; the last row must be (0, 0, 0, 1).
Eigen::Isometry3d decodePose(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                             const std::string& column);
/// float32 [N, 3] -> points.
std::vector<Eigen::Vector3f> decodeF32Points(const std::vector<uint8_t>& bytes,
                                             const std::string& shape_json,
                                             const std::string& column);
/// int32 [F, 3] -> triangles.
std::vector<Eigen::Vector3i> decodeI32Faces(const std::vector<uint8_t>& bytes,
                                            const std::string& shape_json,
                                            const std::string& column);
/// Flat values of a float32 / float64 / int32 array of any shape (host byte order).
std::vector<float> toF32(const Array& array, const std::string& column);
std::vector<double> toF64(const Array& array, const std::string& column);
std::vector<int32_t> toI32(const Array& array, const std::string& column);

/// Binds `array.bytes` to parameter `blob_index` and its shape JSON to `shape_index`.
void bindArray(Statement& statement, int blob_index, int shape_index, const Array& array);
/// Reads the array in result columns `blob_index` / `shape_index` of the current row.
Array columnArray(const Statement& statement, int blob_index, int shape_index, DType dtype,
                  const std::string& column);

}  // namespace fmp::db
