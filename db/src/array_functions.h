// fmp_array / fmp_at: SQL functions that read array blobs, on every connection fmp opens.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fmp/db/blob.h"

struct sqlite3;

namespace fmp::db::internal {

/// Registers fmp_array(blob, shape[, dtype]) and fmp_at(blob, shape, i[, j]) on `db`.
void registerArrayFunctions(sqlite3* db);

/// The array in `bytes` with `shape_json` as nested JSON lists (row-major; a 0-d array is its
/// one value). `dtype` "float64", "float32" or "int32"; empty: float64 for 8 bytes an element,
/// float32 for 4. Throws fmp::Error naming `column` when bytes and shape disagree.
nlohmann::json arrayJson(const std::vector<uint8_t>& bytes, const std::string& shape_json,
                         const std::string& dtype, const std::string& column);

}  // namespace fmp::db::internal
