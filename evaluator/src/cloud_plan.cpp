// Point clouds from files, the robot self-filter, voxel obstacles and planning on a cloud.
#include "fmp/evaluator/cloud_plan.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "fmp/core/collision_checker.h"
#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/settings_fields.h"
#include "fmp/core/sphere_model.h"
#include "fmp/evaluator/planners.h"

namespace fmp::evaluator {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the point cloud");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void checkPointCount(const std::string& path, uint64_t count) {
  if (count > static_cast<uint64_t>(kMaxCloudPoints)) {
    throw Error(path + ": " + std::to_string(count) + " points, more than the cap of " +
                std::to_string(kMaxCloudPoints) + " (downsample the cloud first)");
  }
}

// ---- .npy -------------------------------------------------------------------------------------

/// The value of `key` in a numpy header dict ("{'descr': '<f4', 'fortran_order': False, ...}"),
/// as its raw text up to the next top-level comma.
std::string npyField(const std::string& header, const std::string& key, const std::string& path) {
  const std::string quoted = "'" + key + "'";
  size_t at = header.find(quoted);
  if (at == std::string::npos) throw Error(path + ": .npy header has no '" + key + "'");
  at = header.find(':', at + quoted.size());
  if (at == std::string::npos) throw Error(path + ": .npy header: no value for '" + key + "'");
  size_t end = at + 1;
  int depth = 0;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if ((c == ',' && depth == 0) || c == '}') break;
  }
  std::string value = header.substr(at + 1, end - at - 1);
  value.erase(0, value.find_first_not_of(" "));
  value.erase(value.find_last_not_of(" ") + 1);
  return value;
}

std::vector<Eigen::Vector3f> readNpy(const std::string& path) {
  const std::string bytes = readFile(path);
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0)
    throw Error(path + ": not a .npy file (no \\x93NUMPY magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len = 0, header_at = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    header_at = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(path + ": .npy header truncated");
    for (int i = 0; i < 4; ++i)
      header_len |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    header_at = 12;
  } else {
    throw Error(path + ": .npy format version " + std::to_string(major) +
                " (expected 1.0, 2.0 or 3.0)");
  }
  if (header_at + header_len > bytes.size()) throw Error(path + ": .npy header truncated");
  const std::string header = bytes.substr(header_at, header_len);

  std::string descr = npyField(header, "descr", path);
  descr.erase(std::remove(descr.begin(), descr.end(), '\''), descr.end());
  size_t item = 0;
  if (descr == "<f4" || descr == "=f4") {
    item = 4;
  } else if (descr == "<f8" || descr == "=f8") {
    item = 8;
  } else {
    throw Error(path + ": dtype '" + descr +
                "', expected float32 or float64, little endian ('<f4' or '<f8')");
  }
  if (npyField(header, "fortran_order", path) != "False")
    throw Error(path +
                ": fortran_order is True, expected a C-ordered array (numpy.ascontiguousarray)");

  const std::string shape = npyField(header, "shape", path);
  std::vector<uint64_t> dims;
  for (size_t i = 0; i < shape.size();) {
    if (std::isdigit(static_cast<unsigned char>(shape[i]))) {
      size_t end = i;
      while (end < shape.size() && std::isdigit(static_cast<unsigned char>(shape[end]))) ++end;
      dims.push_back(std::stoull(shape.substr(i, end - i)));
      i = end;
    } else {
      ++i;
    }
  }
  if (dims.size() != 2 || dims[1] != 3)
    throw Error(path + ": shape " + shape + ", expected (P, 3)");
  checkPointCount(path, dims[0]);
  const size_t count = static_cast<size_t>(dims[0]);
  const size_t data_at = header_at + header_len;
  if (bytes.size() - data_at < count * 3 * item) {
    throw Error(path + ": truncated: shape " + shape + " needs " +
                std::to_string(count * 3 * item) + " bytes of data, the file has " +
                std::to_string(bytes.size() - data_at));
  }
  std::vector<Eigen::Vector3f> points(count);
  const char* data = bytes.data() + data_at;
  for (size_t i = 0; i < count; ++i) {
    for (size_t d = 0; d < 3; ++d) {
      if (item == 4) {
        float v;
        std::memcpy(&v, data + (3 * i + d) * 4, 4);
        points[i][static_cast<Eigen::Index>(d)] = v;
      } else {
        double v;
        std::memcpy(&v, data + (3 * i + d) * 8, 8);
        points[i][static_cast<Eigen::Index>(d)] = static_cast<float>(v);
      }
    }
  }
  return points;
}

// ---- .ply -------------------------------------------------------------------------------------

enum class PlyType { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

struct PlyProperty {
  std::string name;
  PlyType type{PlyType::Float32};
  bool list{false};
  PlyType count_type{PlyType::Uint8};
};

struct PlyElement {
  std::string name;
  uint64_t count{0};
  std::vector<PlyProperty> properties;
};

PlyType plyType(const std::string& name, const std::string& where) {
  static const std::vector<std::pair<std::string, PlyType>> kTypes = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::Uint8},
      {"uint8", PlyType::Uint8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::Uint16},  {"uint16", PlyType::Uint16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::Uint32},     {"uint32", PlyType::Uint32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (const auto& [text, type] : kTypes) {
    if (text == name) return type;
  }
  throw Error(where + ": unknown property type '" + name + "'");
}

size_t plySize(PlyType type) {
  switch (type) {
    case PlyType::Int8:
    case PlyType::Uint8:
      return 1;
    case PlyType::Int16:
    case PlyType::Uint16:
      return 2;
    case PlyType::Int32:
    case PlyType::Uint32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 0;
}

/// A little-endian binary value of `type` as double.
double plyValue(const char* at, PlyType type) {
  switch (type) {
    case PlyType::Int8:
      return static_cast<signed char>(*at);
    case PlyType::Uint8:
      return static_cast<unsigned char>(*at);
    case PlyType::Int16: {
      int16_t v;
      std::memcpy(&v, at, 2);
      return v;
    }
    case PlyType::Uint16: {
      uint16_t v;
      std::memcpy(&v, at, 2);
      return v;
    }
    case PlyType::Int32: {
      int32_t v;
      std::memcpy(&v, at, 4);
      return v;
    }
    case PlyType::Uint32: {
      uint32_t v;
      std::memcpy(&v, at, 4);
      return v;
    }
    case PlyType::Float32: {
      float v;
      std::memcpy(&v, at, 4);
      return v;
    }
    case PlyType::Float64: {
      double v;
      std::memcpy(&v, at, 8);
      return v;
    }
  }
  return 0.0;
}

struct PlyHeader {
  bool binary{false};
  std::vector<PlyElement> elements;
  size_t body_at{0};  ///< byte offset of the body
  int body_line{0};   ///< line number of the body's first line
};

PlyHeader readPlyHeader(const std::string& bytes, const std::string& path) {
  PlyHeader h;
  size_t at = 0;
  int line_no = 0;
  bool ended = false, has_format = false;
  while (!ended) {
    if (at >= bytes.size()) throw Error(path + ": .ply header has no end_header");
    size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(at, end - at);
    at = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = path + ":" + std::to_string(line_no);
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (line_no == 1) {
      if (word != "ply") throw Error(where + ": not a .ply file (the first line is not 'ply')");
      continue;
    }
    if (word.empty() || word == "comment" || word == "obj_info") continue;
    if (word == "format") {
      std::string format;
      words >> format;
      if (format == "ascii") {
        h.binary = false;
      } else if (format == "binary_little_endian") {
        h.binary = true;
      } else {
        throw Error(where + ": format '" + format + "', expected ascii or binary_little_endian");
      }
      has_format = true;
    } else if (word == "element") {
      PlyElement e;
      std::string count;
      words >> e.name >> count;
      try {
        size_t used = 0;
        e.count = std::stoull(count, &used);
        if (used != count.size()) throw std::invalid_argument(count);
      } catch (const std::exception&) {
        throw Error(where + ": element " + e.name + ": count '" + count +
                    "' is not a non-negative integer");
      }
      h.elements.push_back(std::move(e));
    } else if (word == "property") {
      if (h.elements.empty()) throw Error(where + ": property before any element");
      PlyProperty p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        p.list = true;
        p.count_type = plyType(count_type, where);
        p.type = plyType(item_type, where);
      } else {
        p.type = plyType(type, where);
        words >> p.name;
      }
      if (p.name.empty()) throw Error(where + ": property without a name");
      h.elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      ended = true;
    } else {
      throw Error(where + ": unknown header keyword '" + word + "'");
    }
  }
  if (!has_format) throw Error(path + ": .ply header has no format line");
  h.body_at = at;
  h.body_line = line_no + 1;
  return h;
}

/// The indices of x, y, z in the vertex element; throws naming the field otherwise.
std::array<size_t, 3> vertexFields(const PlyElement& vertex, const std::string& path) {
  std::array<size_t, 3> fields{};
  const char* names[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const auto it = std::find_if(vertex.properties.begin(), vertex.properties.end(),
                                 [&](const PlyProperty& p) { return p.name == names[d]; });
    if (it == vertex.properties.end())
      throw Error(path + ": element vertex has no property " + names[d]);
    if (it->list || (it->type != PlyType::Float32 && it->type != PlyType::Float64)) {
      throw Error(path + ": element vertex: property " + names[d] +
                  " must be float or double, not an integer or a list");
    }
    fields[static_cast<size_t>(d)] = static_cast<size_t>(it - vertex.properties.begin());
  }
  return fields;
}

/// Binary body: every element before the vertices skipped by its declared types.
std::vector<Eigen::Vector3f> readPlyBinary(const std::string& bytes, const PlyHeader& h,
                                           const std::string& path) {
  size_t at = h.body_at;
  auto need = [&](size_t n, const std::string& what) {
    if (bytes.size() < at + n) throw Error(path + ": truncated binary body in " + what);
  };
  for (const PlyElement& e : h.elements) {
    const bool vertex = e.name == "vertex";
    std::array<size_t, 3> xyz{};
    std::vector<Eigen::Vector3f> points;
    if (vertex) {
      xyz = vertexFields(e, path);
      checkPointCount(path, e.count);
      points.resize(static_cast<size_t>(e.count));
    }
    for (uint64_t i = 0; i < e.count; ++i) {
      const std::string what = "element " + e.name + " " + std::to_string(i);
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.list) {
          need(plySize(p.count_type), what + ", property " + p.name);
          const double n = plyValue(bytes.data() + at, p.count_type);
          at += plySize(p.count_type);
          if (n < 0) throw Error(path + ": " + what + ", property " + p.name + ": negative count");
          const size_t skip = static_cast<size_t>(n) * plySize(p.type);
          need(skip, what + ", property " + p.name);
          at += skip;
          continue;
        }
        need(plySize(p.type), what + ", property " + p.name);
        if (vertex) {
          for (size_t d = 0; d < 3; ++d) {
            if (xyz[d] == k) {
              points[static_cast<size_t>(i)][static_cast<Eigen::Index>(d)] =
                  static_cast<float>(plyValue(bytes.data() + at, p.type));
            }
          }
        }
        at += plySize(p.type);
      }
    }
    if (vertex) return points;
  }
  throw Error(path + ": no element vertex");
}

/// ASCII body: one element instance per line, every element before the vertices skipped.
std::vector<Eigen::Vector3f> readPlyAscii(const std::string& bytes, const PlyHeader& h,
                                          const std::string& path) {
  size_t at = h.body_at;
  int line_no = h.body_line - 1;
  auto nextLine = [&](const std::string& what) {
    while (true) {
      if (at >= bytes.size()) throw Error(path + ": truncated: the body ends before " + what);
      size_t end = bytes.find('\n', at);
      if (end == std::string::npos) end = bytes.size();
      const size_t begin = at;
      at = end + 1;
      ++line_no;
      if (bytes.find_first_not_of(" \t\r", begin) < end) return std::make_pair(begin, end);
    }
  };
  for (const PlyElement& e : h.elements) {
    if (e.name != "vertex") {
      for (uint64_t i = 0; i < e.count; ++i)
        nextLine("element " + e.name + " " + std::to_string(i));
      continue;
    }
    const std::array<size_t, 3> xyz = vertexFields(e, path);
    checkPointCount(path, e.count);
    std::vector<Eigen::Vector3f> points(static_cast<size_t>(e.count));
    for (uint64_t i = 0; i < e.count; ++i) {
      const auto [begin, end] = nextLine("vertex " + std::to_string(i));
      const std::string line = bytes.substr(begin, end - begin);
      const char* c = line.c_str();
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        // A list's count first, then that many items; every value is read as a number.
        char* stop = nullptr;
        const double value = std::strtod(c, &stop);
        if (stop == c) {
          throw Error(path + ":" + std::to_string(line_no) + ": vertex " + std::to_string(i) +
                      ", property " + p.name + ": expected a number");
        }
        c = stop;
        if (!p.list) {
          for (size_t d = 0; d < 3; ++d) {
            if (xyz[d] == k)
              points[static_cast<size_t>(i)][static_cast<Eigen::Index>(d)] =
                  static_cast<float>(value);
          }
          continue;
        }
        for (long item = 0; item < static_cast<long>(value); ++item) {
          std::strtod(c, &stop);
          if (stop == c) {
            throw Error(path + ":" + std::to_string(line_no) + ": vertex " + std::to_string(i) +
                        ", property " + p.name + ": the list ends early");
          }
          c = stop;
        }
      }
    }
    return points;
  }
  throw Error(path + ": no element vertex");
}

std::vector<Eigen::Vector3f> readPly(const std::string& path) {
  const std::string bytes = readFile(path);
  const PlyHeader h = readPlyHeader(bytes, path);
  return h.binary ? readPlyBinary(bytes, h, path) : readPlyAscii(bytes, h, path);
}

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// `q` checked against the robot (size, finite, limits), the message prefixed with `what`.
void checkConfiguration(const RobotModel& robot, const Eigen::VectorXd& q,
                        const std::string& what) {
  if (q.size() != robot.dof()) {
    throw Error(what + ": " + std::to_string(q.size()) + " joint values, expected " +
                std::to_string(robot.dof()) + " (the joints of " + robot.name() + ")");
  }
  try {
    robot.checkConfiguration(q);
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
}

}  // namespace

std::vector<Eigen::Vector3f> readPointCloud(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".npy") return readNpy(path);
  if (ext == ".ply") return readPly(path);
  throw Error(path + ": unknown point cloud format '" + ext + "' (expected .npy or .ply)");
}

SelfFilterResult removeRobotPoints(const RobotModel& robot, const Eigen::VectorXd& q,
                                   const std::vector<Eigen::Vector3f>& points, double margin_m) {
  if (!std::isfinite(margin_m) || margin_m < 0)
    throw Error("self-filter margin: expected a finite value >= 0 m, got " +
                std::to_string(margin_m));
  KinematicsData kin(robot);
  forwardKinematics(robot, kin, q);
  // Spheres posed in the base frame and inflated, grouped by body behind a bounding sphere.
  struct Body {
    Eigen::Vector3d centre{Eigen::Vector3d::Zero()};
    double radius2{0.0};
    std::vector<std::pair<Eigen::Vector3d, double>> spheres;  ///< centre, squared radius
  };
  std::vector<Body> bodies;
  std::vector<int> body_of(robot.links().size(), -1);
  for (const CollisionSphere& s : robotSpheres(robot)) {
    int& b = body_of[static_cast<size_t>(s.body)];
    if (b < 0) {
      b = static_cast<int>(bodies.size());
      bodies.emplace_back();
    }
    const Eigen::Vector3d c = kin.base_T_link[static_cast<size_t>(s.body)] * s.center_body;
    const double r = s.radius_m + margin_m;
    bodies[static_cast<size_t>(b)].spheres.emplace_back(c, r * r);
  }
  for (Body& body : bodies) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& s : body.spheres) mean += s.first;
    body.centre = mean / static_cast<double>(body.spheres.size());
    double reach = 0.0;
    for (const auto& s : body.spheres)
      reach = std::max(reach, (s.first - body.centre).norm() + std::sqrt(s.second));
    body.radius2 = reach * reach;
  }

  SelfFilterResult out;
  out.points_in = static_cast<int64_t>(points.size());
  out.kept.reserve(points.size());
  for (const Eigen::Vector3f& pf : points) {
    if (!pf.allFinite()) {
      ++out.points_invalid;
      continue;
    }
    const Eigen::Vector3d p = pf.cast<double>();
    bool on_robot = false;
    for (const Body& body : bodies) {
      if ((p - body.centre).squaredNorm() > body.radius2) continue;
      for (const auto& s : body.spheres) {
        if ((p - s.first).squaredNorm() <= s.second) {
          on_robot = true;
          break;
        }
      }
      if (on_robot) break;
    }
    if (on_robot) {
      ++out.points_removed;
    } else {
      out.kept.push_back(pf);
    }
  }
  return out;
}

CloudObstacles cloudObstacles(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  if (!std::isfinite(voxel_m) || voxel_m <= 0)
    throw Error("voxel: expected a finite edge > 0 m, got " + std::to_string(voxel_m));
  using Key = std::tuple<int64_t, int64_t, int64_t>;  // z, y, x: runs along x are neighbours
  std::vector<Key> keys;
  keys.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const auto cell = [&](int d) {
      return static_cast<int64_t>(std::floor(static_cast<double>(p[d]) / voxel_m));
    };
    keys.emplace_back(cell(2), cell(1), cell(0));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

  CloudObstacles out;
  out.voxels = static_cast<int64_t>(keys.size());
  std::vector<std::pair<size_t, size_t>> runs;  // [first, last] key index
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto& [z, y, x] = keys[i];
    if (!runs.empty()) {
      const auto& [pz, py, px] = keys[runs.back().second];
      if (pz == z && py == y && px + 1 == x) {
        runs.back().second = i;
        continue;
      }
    }
    runs.emplace_back(i, i);
  }
  if (static_cast<int64_t>(runs.size()) > kMaxCloudObstacles) {
    throw Error("point cloud: " + std::to_string(runs.size()) + " boxes at voxel " +
                std::to_string(voxel_m) + " m (" + std::to_string(out.voxels) +
                " occupied voxels), more than the cap of " + std::to_string(kMaxCloudObstacles) +
                " obstacles; give a larger voxel or crop the cloud to the robot's workspace");
  }
  out.boxes.reserve(runs.size());
  for (const auto& [first, last] : runs) {
    const auto& [z, y, x0] = keys[first];
    const int64_t x1 = std::get<2>(keys[last]);
    Obstacle o;
    o.name = "cloud/" + std::to_string(out.boxes.size());
    Box box;
    box.size_m = Eigen::Vector3d(static_cast<double>(x1 - x0 + 1) * voxel_m, voxel_m, voxel_m);
    o.shape = box;
    o.base_T_shape = Eigen::Isometry3d::Identity();
    o.base_T_shape.translation() = Eigen::Vector3d(
        (static_cast<double>(x0 + x1) / 2.0 + 0.5) * voxel_m,
        (static_cast<double>(y) + 0.5) * voxel_m, (static_cast<double>(z) + 0.5) * voxel_m);
    out.boxes.push_back(std::move(o));
  }
  return out;
}

nlohmann::json CloudPlanSettings::toJson() const { return settings::toJson(*this); }

CloudPlanResult planOnCloud(const policy::FlowPolicy& policy, const RobotModel& robot,
                            const std::vector<Eigen::Vector3f>& cloud, const Eigen::VectorXd& start,
                            const Eigen::VectorXd& goal, const CloudPlanSettings& settings) {
  const auto t_total = std::chrono::steady_clock::now();
  checkConfiguration(robot, start, "start");
  checkConfiguration(robot, goal, "goal");
  if (settings.sample.candidates < 1)
    throw Error("candidates: expected N >= 1, got " + std::to_string(settings.sample.candidates));
  CloudPlanResult out;

  auto t0 = std::chrono::steady_clock::now();
  SelfFilterResult filtered = removeRobotPoints(robot, start, cloud, settings.margin_m);
  out.times.filter_s = secondsSince(t0);
  out.points_in = filtered.points_in;
  out.points_removed = filtered.points_removed;
  out.points_invalid = filtered.points_invalid;
  out.points_kept = static_cast<int64_t>(filtered.kept.size());
  if (filtered.kept.empty()) {
    throw Error("point cloud: no point is left of " + std::to_string(out.points_in) + " (" +
                std::to_string(out.points_removed) + " on the robot with a margin of " +
                std::to_string(settings.margin_m) + " m, " + std::to_string(out.points_invalid) +
                " not finite); the policy needs a scene cloud");
  }

  t0 = std::chrono::steady_clock::now();
  const CloudObstacles obstacles = cloudObstacles(filtered.kept, settings.voxel_m);
  out.voxels = obstacles.voxels;
  out.obstacles = static_cast<int64_t>(obstacles.boxes.size());
  const std::unique_ptr<CollisionChecker> screen = makeChecker(CheckerKind::Spheres, robot);
  screen->setObstacles(obstacles.boxes);
  out.times.obstacles_s = secondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  policy::PolicyQuery query;
  query.start = start;
  query.goal = goal;
  query.scene_points = std::move(filtered.kept);
  const policy::Candidates drawn = policy.sample(query, settings.sample);
  out.times.sample_s = secondsSince(t0);
  out.candidates = static_cast<int>(drawn.paths.size());

  t0 = std::chrono::steady_clock::now();
  KinematicsData kin(robot);
  forwardKinematics(robot, kin, goal);
  const Eigen::Isometry3d goal_pose = endEffectorPose(robot, kin);
  const BestOfNResult sel = selectBestOfN(*screen, drawn.paths, goal_pose, settings.best_of_n);
  out.times.select_s = secondsSince(t0);
  out.chosen = sel.chosen;
  out.satisfied = sel.satisfied;
  out.path = sel.path;

  out.step_rad = policy.maxStepRad() > 0 ? policy.maxStepRad() : settings.max_step_rad;
  if (out.satisfied) {
    t0 = std::chrono::steady_clock::now();
    CollisionWorld judge(robot);
    judge.setObstacles(obstacles.boxes);
    out.goal_completion =
        completeToGoal(judge, out.path, goal, out.step_rad, settings.motion_resolution_rad);
    out.times.complete_s = secondsSince(t0);
  }
  out.times.total_s = secondsSince(t_total);
  return out;
}

nlohmann::json cloudPlanToJson(const CloudPlanResult& result, const CloudPlanSettings& settings,
                               const std::string& model_hash) {
  nlohmann::json path = nlohmann::json::array();
  for (const Eigen::VectorXd& q : result.path)
    path.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  const CloudPlanTimes& t = result.times;
  return {{"path", path},
          {"waypoints", result.path.size()},
          {"satisfied", result.satisfied},
          {"chosen", result.chosen},
          {"candidates", result.candidates},
          {"goal_completion", result.goal_completion},
          {"step_rad", result.step_rad},
          {"points_in", result.points_in},
          {"points_removed", result.points_removed},
          {"points_invalid", result.points_invalid},
          {"points_kept", result.points_kept},
          {"voxels", result.voxels},
          {"obstacles", result.obstacles},
          {"settings", settings.toJson()},
          {"model_hash", model_hash},
          {"times_s",
           {{"filter", t.filter_s},
            {"obstacles", t.obstacles_s},
            {"sample", t.sample_s},
            {"select", t.select_s},
            {"complete", t.complete_s},
            {"total", t.total_s}}}};
}

void writeCloudPlan(const std::string& path, const RobotModel& robot, const CloudPlanResult& result,
                    const CloudPlanSettings& settings, const std::string& model_hash) {
  const std::string ext = lowerExtension(path);
  if (ext != ".json" && ext != ".csv")
    throw Error(path + ": unknown output format '" + ext + "' (expected .json or .csv)");
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot write");
  if (ext == ".json") {
    out << cloudPlanToJson(result, settings, model_hash).dump() << "\n";
  } else {
    const std::vector<std::string> names = robot.chainJointNames();
    for (size_t j = 0; j < names.size(); ++j) out << (j ? "," : "") << names[j];
    out << "\n";
    out.precision(17);
    for (const Eigen::VectorXd& q : result.path) {
      for (Eigen::Index j = 0; j < q.size(); ++j) out << (j ? "," : "") << q[j];
      out << "\n";
    }
  }
  if (!out) throw Error(path + ": write failed");
}

}  // namespace fmp::evaluator
