// fmp's on-disk cache folder and its atomic writes (see cache.h).
#include "fmp/core/cache.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace fmp {
namespace fs = std::filesystem;

fs::path cacheFolder(const std::string& kind, const std::string& cache_dir) {
  if (!cache_dir.empty()) return fs::path(cache_dir) / kind;
  if (const char* d = std::getenv("FMP_CACHE_DIR"); d && *d) return fs::path(d) / kind;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return fs::path(d) / "fmp" / kind;
  if (const char* d = std::getenv("HOME"); d && *d) return fs::path(d) / ".cache" / "fmp" / kind;
  return {};
}

bool writeCacheFile(const fs::path& file, const std::string& text) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return false;
  const fs::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) return false;
    out << text;
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      return false;
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

std::string readCacheFile(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return "";
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace fmp
