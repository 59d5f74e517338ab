// Little-endian array blobs: encoding, shape JSON and checked decoding.
#include "fmp/db/blob.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "fmp/core/error.h"
#include "fmp/db/database.h"

#if !defined(__BYTE_ORDER__) || !defined(__ORDER_LITTLE_ENDIAN__)
#error "fmp::db needs __BYTE_ORDER__ to store arrays little-endian"
#endif

namespace fmp::db {
namespace {

constexpr bool kHostIsLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

template <typename T>
void storeLittleEndian(T value, uint8_t* out) {
  std::memcpy(out, &value, sizeof(T));
  if constexpr (!kHostIsLittleEndian) std::reverse(out, out + sizeof(T));
}

template <typename T>
T loadLittleEndian(const uint8_t* in) {
  uint8_t buf[sizeof(T)];
  std::memcpy(buf, in, sizeof(T));
  if constexpr (!kHostIsLittleEndian) std::reverse(buf, buf + sizeof(T));
  T value;
  std::memcpy(&value, buf, sizeof(T));
  return value;
}

template <typename T>
constexpr DType dtypeOf();
template <>
constexpr DType dtypeOf<float>() {
  return DType::Float32;
}
template <>
constexpr DType dtypeOf<double>() {
  return DType::Float64;
}
template <>
constexpr DType dtypeOf<int32_t>() {
  return DType::Int32;
}

static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559, "float must be IEEE");
static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559, "double: IEEE");

// Multiplies the dimensions; -1 on overflow.
int64_t checkedProduct(const std::vector<int64_t>& shape) {
  int64_t product = 1;
  for (int64_t dim : shape) {
    if (dim < 0) return -1;
    if (dim != 0 && product > std::numeric_limits<int64_t>::max() / dim) return -1;
    product *= dim;
  }
  return product;
}

// Refuses a shape whose nonzero dimensions span more than a blob can hold at `item` bytes each.
void checkSpan(const std::vector<int64_t>& shape, int64_t item, const std::string& json,
               const std::string& column) {
  int64_t span = item;
  for (int64_t dim : shape) {
    if (dim == 0) continue;
    if (span > kMaxBlobBytes / dim) {
      throw Error(column + ": shape " + json + " spans more than a blob can hold (its nonzero " +
                  "dimensions need over " + std::to_string(kMaxBlobBytes) + " bytes" +
                  (item > 1 ? " at " + std::to_string(item) + " bytes each" : std::string()) + ")");
    }
    span *= dim;
  }
}

template <typename T>
Array encodeValues(const T* values, size_t count, std::vector<int64_t> shape) {
  Array array;
  array.dtype = dtypeOf<T>();
  array.shape = std::move(shape);
  array.bytes.resize(count * sizeof(T));
  for (size_t i = 0; i < count; ++i)
    storeLittleEndian(values[i], array.bytes.data() + i * sizeof(T));
  return array;
}

template <typename T>
std::vector<T> decodeValues(const Array& array, const std::string& column) {
  if (array.dtype != dtypeOf<T>()) {
    throw Error(column + ": expected a " + dtypeName(dtypeOf<T>()) + " array, got " +
                dtypeName(array.dtype));
  }
  const size_t count = array.bytes.size() / sizeof(T);
  if (count * sizeof(T) != array.bytes.size() ||
      static_cast<int64_t>(count) != array.elementCount()) {
    throw Error(column + ": " + std::to_string(array.bytes.size()) + " bytes do not hold shape " +
                shapeToJson(array.shape) + " of " + dtypeName(array.dtype));
  }
  std::vector<T> values(count);
  for (size_t i = 0; i < count; ++i) {
    values[i] = loadLittleEndian<T>(array.bytes.data() + i * sizeof(T));
  }
  return values;
}

void requireShape(const Array& array, const std::vector<int64_t>& expected,
                  const std::string& column) {
  // -1 in `expected` matches any length.
  bool ok = array.shape.size() == expected.size();
  for (size_t i = 0; ok && i < expected.size(); ++i) {
    ok = expected[i] < 0 || expected[i] == array.shape[i];
  }
  if (!ok) {
    std::string want = "[";
    for (size_t i = 0; i < expected.size(); ++i) {
      want +=
          (i > 0 ? "," : "") + (expected[i] < 0 ? std::string("*") : std::to_string(expected[i]));
    }
    want += "]";
    throw Error(column + ": expected shape " + want + ", got " + shapeToJson(array.shape));
  }
}

}  // namespace

const char* dtypeName(DType dtype) {
  switch (dtype) {
    case DType::Float32:
      return "float32";
    case DType::Float64:
      return "float64";
    case DType::Int32:
      return "int32";
  }
  return "unknown";
}

size_t itemSize(DType dtype) {
  switch (dtype) {
    case DType::Float32:
      return 4;
    case DType::Float64:
      return 8;
    case DType::Int32:
      return 4;
  }
  return 0;
}

int64_t Array::elementCount() const { return checkedProduct(shape); }

std::string shapeToJson(const std::vector<int64_t>& shape) {
  std::string out = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ',';
    out += std::to_string(shape[i]);
  }
  out += ']';
  return out;
}

std::vector<int64_t> shapeFromJson(const std::string& json, const std::string& column) {
  const auto fail = [&]() -> Error {
    return Error(column + ": shape must be a JSON array of non-negative integers, got '" + json +
                 "'");
  };
  const nlohmann::json parsed = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!parsed.is_array()) throw fail();
  std::vector<int64_t> shape;
  shape.reserve(parsed.size());
  for (const auto& dim : parsed) {
    if (dim.is_number_unsigned()) {
      const auto value = dim.get<uint64_t>();
      if (value > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) throw fail();
      shape.push_back(static_cast<int64_t>(value));
    } else if (dim.is_number_integer()) {
      const auto value = dim.get<int64_t>();
      if (value < 0) throw fail();
      shape.push_back(value);
    } else {
      throw fail();
    }
  }
  checkSpan(shape, 1, json, column);
  return shape;
}

Array makeArray(DType dtype, std::vector<uint8_t> bytes, const std::string& shape_json,
                const std::string& column) {
  Array array;
  array.dtype = dtype;
  array.shape = shapeFromJson(shape_json, column);
  const auto item = static_cast<int64_t>(itemSize(dtype));
  checkSpan(array.shape, item, shape_json, column);  // so count * item fits in int64
  const int64_t count = array.elementCount();
  if (static_cast<uint64_t>(count * item) != bytes.size()) {
    throw Error(column + ": blob has " + std::to_string(bytes.size()) + " bytes but shape " +
                shapeToJson(array.shape) + " of " + dtypeName(dtype) + " needs " +
                std::to_string(count * item));
  }
  array.bytes = std::move(bytes);
  return array;
}

Array encodeF64Matrix(const Eigen::MatrixXd& matrix) {
  // Eigen stores column-major; the file format is row-major.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = matrix;
  return encodeValues(row_major.data(), static_cast<size_t>(row_major.size()),
                      {static_cast<int64_t>(matrix.rows()), static_cast<int64_t>(matrix.cols())});
}

Array encodeF64Vector(const Eigen::VectorXd& vector) {
  return encodeValues(vector.data(), static_cast<size_t>(vector.size()),
                      {static_cast<int64_t>(vector.size())});
}

Array encodePose(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> row_major = pose.matrix();
  return encodeValues(row_major.data(), 16, {4, 4});
}

Array encodeF32Points(const std::vector<Eigen::Vector3f>& points) {
  std::vector<float> flat;
  flat.reserve(points.size() * 3);
  for (const auto& p : points) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
  return encodeValues(flat.data(), flat.size(), {static_cast<int64_t>(points.size()), 3});
}

Array encodeI32Faces(const std::vector<Eigen::Vector3i>& faces) {
  std::vector<int32_t> flat;
  flat.reserve(faces.size() * 3);
  for (const auto& f : faces) flat.insert(flat.end(), {f.x(), f.y(), f.z()});
  return encodeValues(flat.data(), flat.size(), {static_cast<int64_t>(faces.size()), 3});
}

Array encodeF32(const std::vector<float>& values, const std::vector<int64_t>& shape) {
  if (checkedProduct(shape) != static_cast<int64_t>(values.size())) {
    throw Error("encodeF32: shape " + shapeToJson(shape) + " does not hold " +
                std::to_string(values.size()) + " values");
  }
  return encodeValues(values.data(), values.size(), shape);
}

Array encodeI32(const std::vector<int32_t>& values, const std::vector<int64_t>& shape) {
  if (checkedProduct(shape) != static_cast<int64_t>(values.size())) {
    throw Error("encodeI32: shape " + shapeToJson(shape) + " does not hold " +
                std::to_string(values.size()) + " values");
  }
  return encodeValues(values.data(), values.size(), shape);
}

std::vector<float> toF32(const Array& array, const std::string& column) {
  return decodeValues<float>(array, column);
}
std::vector<double> toF64(const Array& array, const std::string& column) {
  return decodeValues<double>(array, column);
}
std::vector<int32_t> toI32(const Array& array, const std::string& column) {
  return decodeValues<int32_t>(array, column);
}

Eigen::MatrixXd decodeF64Matrix(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                                const std::string& column) {
  const Array array = makeArray(DType::Float64, bytes, shape_json, column);
  requireShape(array, {-1, -1}, column);
  const std::vector<double> values = decodeValues<double>(array, column);
  const auto rows = static_cast<Eigen::Index>(array.shape[0]);
  const auto cols = static_cast<Eigen::Index>(array.shape[1]);
  // Empty: no copy, whose loop would still walk every column of a 0 x 10^8 matrix.
  if (values.empty()) return Eigen::MatrixXd(rows, cols);
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), rows, cols);
}

Eigen::VectorXd decodeF64Vector(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                                const std::string& column) {
  const Array array = makeArray(DType::Float64, bytes, shape_json, column);
  requireShape(array, {-1}, column);
  const std::vector<double> values = decodeValues<double>(array, column);
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

Eigen::Isometry3d decodePose(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                             const std::string& column) {
  const Array array = makeArray(DType::Float64, bytes, shape_json, column);
  requireShape(array, {4, 4}, column);
  const std::vector<double> values = decodeValues<double>(array, column);
  const Eigen::Matrix4d matrix =
      Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(values.data());
  if (matrix(3, 0) != 0.0 || matrix(3, 1) != 0.0 || matrix(3, 2) != 0.0 || matrix(3, 3) != 1.0) {
    throw Error(column + ": last row of a pose must be [0,0,0,1], got [" +
                std::to_string(matrix(3, 0)) + "," + std::to_string(matrix(3, 1)) + "," +
                std::to_string(matrix(3, 2)) + "," + std::to_string(matrix(3, 3)) + "]");
  }
  Eigen::Isometry3d pose;
  pose.matrix() = matrix;
  return pose;
}

std::vector<Eigen::Vector3f> decodeF32Points(const std::vector<uint8_t>& bytes,
                                             const std::string& shape_json,
                                             const std::string& column) {
  const Array array = makeArray(DType::Float32, bytes, shape_json, column);
  requireShape(array, {-1, 3}, column);
  const std::vector<float> values = decodeValues<float>(array, column);
  std::vector<Eigen::Vector3f> points(values.size() / 3);
  for (size_t i = 0; i < points.size(); ++i) {
    points[i] = Eigen::Vector3f(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
  }
  return points;
}

std::vector<Eigen::Vector3i> decodeI32Faces(const std::vector<uint8_t>& bytes,
                                            const std::string& shape_json,
                                            const std::string& column) {
  const Array array = makeArray(DType::Int32, bytes, shape_json, column);
  requireShape(array, {-1, 3}, column);
  const std::vector<int32_t> values = decodeValues<int32_t>(array, column);
  std::vector<Eigen::Vector3i> faces(values.size() / 3);
  for (size_t i = 0; i < faces.size(); ++i) {
    faces[i] = Eigen::Vector3i(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
  }
  return faces;
}

void bindArray(Statement& statement, int blob_index, int shape_index, const Array& array) {
  statement.bind(blob_index, array.bytes);
  statement.bind(shape_index, shapeToJson(array.shape));
}

Array columnArray(const Statement& statement, int blob_index, int shape_index, DType dtype,
                  const std::string& column) {
  if (statement.columnIsNull(blob_index) || statement.columnIsNull(shape_index)) {
    throw Error(column + ": is NULL (no array stored)");
  }
  return makeArray(dtype, statement.columnBlob(blob_index), statement.columnText(shape_index),
                   column);
}

}  // namespace fmp::db
