// fmp's on-disk cache of derived robot data (convex pieces, fitted sphere models), keyed by
// content hash, so a result computed once is read by every later process.
#pragma once

#include <filesystem>
#include <string>

namespace fmp {

/// The cache folder for one kind of entry ("convex", "spheres"): `<cache_dir>/<kind>` when
/// `cache_dir` is given, else under $FMP_CACHE_DIR, $XDG_CACHE_HOME/fmp or ~/.cache/fmp; empty
/// when none of them is set (nothing is cached then).
std::filesystem::path cacheFolder(const std::string& kind, const std::string& cache_dir = "");

/// Writes the text through a temporary file and a rename, so a reader never sees half a file.
/// A cache that cannot be written is not an error: returns false and leaves nothing behind.
bool writeCacheFile(const std::filesystem::path& file, const std::string& text);

/// The file's text, or "" when it does not exist or cannot be read.
std::string readCacheFile(const std::filesystem::path& file);

}  // namespace fmp
