// fmp_array / fmp_at over the little-endian array blobs, as SQLite scalar functions.
#include "array_functions.h"

#include <sqlite3.h>

#include <cmath>

#include "fmp/core/error.h"

namespace fmp::db::internal {
namespace {

DType resolveDtype(const std::vector<uint8_t>& bytes, const std::vector<int64_t>& shape,
                   const std::string& dtype, const std::string& column) {
  if (dtype == "float64") return DType::Float64;
  if (dtype == "float32") return DType::Float32;
  if (dtype == "int32") return DType::Int32;
  if (!dtype.empty())
    throw Error(column + ": unknown dtype '" + dtype + "' (float64, float32 or int32)");
  int64_t count = 1;
  for (int64_t d : shape) count *= d;  // shapeFromJson checked that this fits
  const auto n = static_cast<uint64_t>(count);
  if (n == 0 || (n <= bytes.size() / 8 && bytes.size() == n * 8)) return DType::Float64;
  if (n <= bytes.size() / 4 && bytes.size() == n * 4) return DType::Float32;
  throw Error(column + ": blob has " + std::to_string(bytes.size()) +
              " bytes, which is neither 4 nor 8 bytes for each of the " + std::to_string(count) +
              " elements of shape " + shapeToJson(shape));
}

/// The values of any dtype as doubles (float32 and int32 convert exactly).
std::vector<double> valuesOf(const Array& array, const std::string& column) {
  if (array.dtype == DType::Float64) return toF64(array, column);
  if (array.dtype == DType::Float32) {
    const std::vector<float> v = toF32(array, column);
    return std::vector<double>(v.begin(), v.end());
  }
  const std::vector<int32_t> v = toI32(array, column);
  return std::vector<double>(v.begin(), v.end());
}

/// A blob checked against its shape and read as doubles, with the dtype it was read as.
struct DecodedArray {
  std::vector<int64_t> shape;
  DType dtype{DType::Float64};
  std::vector<double> values;
};

DecodedArray decode(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                    const std::string& dtype, const std::string& column) {
  DecodedArray a;
  a.shape = shapeFromJson(shape_json, column);
  a.dtype = resolveDtype(bytes, a.shape, dtype, column);
  a.values = valuesOf(makeArray(a.dtype, bytes, shape_json, column), column);
  return a;
}

nlohmann::json element(const std::vector<double>& values, size_t i, DType dtype) {
  const double v = values[i];
  if (dtype == DType::Int32) return static_cast<int64_t>(v);
  if (!std::isfinite(v)) return nullptr;  // JSON has no nan or inf
  return v;
}

nlohmann::json nest(const std::vector<double>& values, const std::vector<int64_t>& shape,
                    size_t dim, size_t& next, DType dtype) {
  if (dim == shape.size()) return element(values, next++, dtype);
  nlohmann::json out = nlohmann::json::array();
  for (int64_t k = 0; k < shape[dim]; ++k) out.push_back(nest(values, shape, dim + 1, next, dtype));
  return out;
}

std::vector<uint8_t> blobArg(sqlite3_value* v) {
  const auto* data = static_cast<const uint8_t*>(sqlite3_value_blob(v));
  const int n = sqlite3_value_bytes(v);
  return data == nullptr ? std::vector<uint8_t>() : std::vector<uint8_t>(data, data + n);
}

std::string textArg(sqlite3_value* v) {
  const auto* text = reinterpret_cast<const char*>(sqlite3_value_text(v));
  return text == nullptr ? std::string()
                         : std::string(text, static_cast<size_t>(sqlite3_value_bytes(v)));
}

void arrayFunction(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  if (sqlite3_value_type(argv[0]) == SQLITE_NULL || sqlite3_value_type(argv[1]) == SQLITE_NULL) {
    sqlite3_result_null(ctx);
    return;
  }
  try {
    const std::string text = arrayJson(blobArg(argv[0]), textArg(argv[1]),
                                       argc > 2 ? textArg(argv[2]) : std::string(), "fmp_array")
                                 .dump();
    sqlite3_result_text(ctx, text.c_str(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
    sqlite3_result_subtype(ctx, 'J');  // JSON, for json_extract and friends
  } catch (const std::exception& e) {
    sqlite3_result_error(ctx, e.what(), -1);
  }
}

void atFunction(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  if (sqlite3_value_type(argv[0]) == SQLITE_NULL || sqlite3_value_type(argv[1]) == SQLITE_NULL) {
    sqlite3_result_null(ctx);
    return;
  }
  try {
    const std::string shape_json = textArg(argv[1]);
    const DecodedArray a = decode(blobArg(argv[0]), shape_json, "", "fmp_at");
    const std::vector<int64_t>& shape = a.shape;
    const std::vector<double>& values = a.values;
    // One index: the flat (row-major) element; two: [i][j] of a matrix.
    const int64_t i = sqlite3_value_int64(argv[2]);
    int64_t flat = i;
    if (argc > 3) {
      if (shape.size() != 2)
        throw Error("fmp_at: two indices need a matrix, the shape is " + shape_json);
      const int64_t j = sqlite3_value_int64(argv[3]);
      if (i < 0 || i >= shape[0] || j < 0 || j >= shape[1]) {
        throw Error("fmp_at: index [" + std::to_string(i) + "][" + std::to_string(j) +
                    "] is outside shape " + shape_json);
      }
      flat = i * shape[1] + j;
    } else if (i < 0 || i >= static_cast<int64_t>(values.size())) {
      throw Error("fmp_at: index " + std::to_string(i) + " is outside the " +
                  std::to_string(values.size()) + " elements of shape " + shape_json);
    }
    const double v = values[static_cast<size_t>(flat)];
    if (a.dtype == DType::Int32) {
      sqlite3_result_int64(ctx, static_cast<int64_t>(v));
    } else {
      sqlite3_result_double(ctx, v);
    }
  } catch (const std::exception& e) {
    sqlite3_result_error(ctx, e.what(), -1);
  }
}

}  // namespace

nlohmann::json arrayJson(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                         const std::string& dtype, const std::string& column) {
  const DecodedArray a = decode(bytes, shape_json, dtype, column);
  size_t next = 0;
  return nest(a.values, a.shape, 0, next, a.dtype);
}

void registerArrayFunctions(sqlite3* db) {
  const int flags = SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS;
  for (int argc : {2, 3})
    sqlite3_create_function_v2(db, "fmp_array", argc, flags, nullptr, arrayFunction, nullptr,
                               nullptr, nullptr);
  for (int argc : {3, 4})
    sqlite3_create_function_v2(db, "fmp_at", argc, flags, nullptr, atFunction, nullptr, nullptr,
                               nullptr);
}

}  // namespace fmp::db::internal
