// Path length, smoothness, jerk; interpolation and arc-length resampling.
#include "fmp/core/path_metrics.h"

#include <algorithm>
#include <cmath>

#include "fmp/core/error.h"

namespace fmp {

double pathLength(const JointPath& path) {
  double total = 0.0;
  for (size_t t = 1; t < path.size(); ++t) total += (path[t] - path[t - 1]).norm();
  return total;
}

double pathSmoothness(const JointPath& path) {
  if (path.size() < 3) return 0.0;
  double total = 0.0;
  for (size_t t = 1; t + 1 < path.size(); ++t)
    total += (path[t + 1] - 2 * path[t] + path[t - 1]).norm();
  return total / static_cast<double>(path.size() - 2);
}

double pathJerk(const JointPath& path) {
  if (path.size() < 4) return 0.0;
  double total = 0.0;
  for (size_t t = 1; t + 2 < path.size(); ++t) {
    total += (path[t + 2] - 3 * path[t + 1] + 3 * path[t] - path[t - 1]).norm();
  }
  return total / static_cast<double>(path.size() - 3);
}

double maxStep(const JointPath& path) {
  double m = 0.0;
  for (size_t t = 1; t < path.size(); ++t)
    m = std::max(m, (path[t] - path[t - 1]).cwiseAbs().maxCoeff());
  return m;
}

JointPath interpolateToMaxStep(const JointPath& path, double max_step) {
  if (!(max_step > 0))
    throw Error("interpolateToMaxStep: max_step must be > 0, got " + std::to_string(max_step));
  if (path.empty()) return {};
  JointPath out{path.front()};
  for (size_t t = 1; t < path.size(); ++t) {
    const Eigen::VectorXd d = path[t] - path[t - 1];
    const int n =
        std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / max_step - 1e-12)));
    for (int i = 1; i <= n; ++i) out.push_back(path[t - 1] + d * (static_cast<double>(i) / n));
  }
  return out;
}

JointPath resampleUniform(const JointPath& path, int count) {
  if (count < 2)
    throw Error("resampleUniform: need at least 2 waypoints, got " + std::to_string(count));
  if (path.empty()) return {};
  if (path.size() == 1) return JointPath(static_cast<size_t>(count), path.front());
  std::vector<double> s{0.0};
  for (size_t t = 1; t < path.size(); ++t) s.push_back(s.back() + (path[t] - path[t - 1]).norm());
  JointPath out;
  out.reserve(static_cast<size_t>(count));
  size_t seg = 1;
  for (int i = 0; i < count; ++i) {
    const double target = s.back() * i / (count - 1);
    while (seg + 1 < s.size() && s[seg] < target) ++seg;
    const double len = s[seg] - s[seg - 1];
    const double u = len > 0 ? std::clamp((target - s[seg - 1]) / len, 0.0, 1.0) : 0.0;
    out.push_back(path[seg - 1] + u * (path[seg] - path[seg - 1]));
  }
  out.front() = path.front();
  out.back() = path.back();
  return out;
}

}  // namespace fmp
