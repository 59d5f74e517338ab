// Farthest point sampling, ball query and the robot cloud (see point_sets.h).
#include "point_sets.h"

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <numeric>

#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/rng.h"
#include "fmp/core/tessellate.h"
#include "fmp/generator/point_cloud.h"

namespace fmp::policy {

std::vector<int64_t> farthestPointSample(const float* points, int n, int count) {
  if (count > n || count <= 0)
    throw Error("farthest point sampling: asked for " + std::to_string(count) + " of " +
                std::to_string(n) + " points");
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(count));
  std::vector<float> dist(static_cast<size_t>(n), std::numeric_limits<float>::max());
  int64_t current = 0;
  for (int c = 0; c < count; ++c) {
    out.push_back(current);
    const float* p = points + 3 * current;
    int64_t best = 0;
    float best_d = -1.0f;
    for (int i = 0; i < n; ++i) {
      const float* q = points + 3 * i;
      const float dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
      const float d = std::min(dist[static_cast<size_t>(i)], dx * dx + dy * dy + dz * dz);
      dist[static_cast<size_t>(i)] = d;
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    current = best;
  }
  return out;
}

std::vector<int64_t> ballQuery(const float* points, int n, const float* centres, int m,
                               float radius, int k) {
  std::vector<int64_t> out(static_cast<size_t>(m) * static_cast<size_t>(k));
  const float r2 = radius * radius;
  for (int c = 0; c < m; ++c) {
    const float* p = centres + 3 * c;
    int found = 0;
    int64_t nearest = 0;
    float nearest_d = std::numeric_limits<float>::max();
    int64_t* row = out.data() + static_cast<size_t>(c) * static_cast<size_t>(k);
    for (int i = 0; i < n && found < k; ++i) {
      const float* q = points + 3 * i;
      const float dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
      const float d = dx * dx + dy * dy + dz * dz;
      if (d <= r2) row[found++] = i;
      if (d < nearest_d) {
        nearest_d = d;
        nearest = i;
      }
    }
    if (found == 0) row[found++] = nearest;
    for (int j = found; j < k; ++j) row[j] = row[0];
  }
  return out;
}

std::vector<float> resamplePoints(const std::vector<Eigen::Vector3f>& points, int count) {
  if (points.empty()) throw Error("the scene has no point cloud");
  std::vector<float> out(static_cast<size_t>(count) * 3);
  const size_t n = points.size();
  for (int i = 0; i < count; ++i) {
    const size_t src = n >= static_cast<size_t>(count)
                           ? static_cast<size_t>(i) * n / static_cast<size_t>(count)
                           : static_cast<size_t>(i) % n;
    for (int d = 0; d < 3; ++d) out[static_cast<size_t>(3 * i + d)] = points[src][d];
  }
  return out;
}

namespace {

std::vector<float> gatherPoints(const std::vector<float>& points, const std::vector<int64_t>& idx) {
  std::vector<float> out(idx.size() * 3);
  for (size_t i = 0; i < idx.size(); ++i)
    for (size_t d = 0; d < 3; ++d) out[3 * i + d] = points[3 * static_cast<size_t>(idx[i]) + d];
  return out;
}

}  // namespace

Grouping sceneGrouping(const std::vector<float>& points, const ModelConfig& c) {
  const int n = static_cast<int>(points.size() / 3);
  Grouping g;
  g.sa1_centres = farthestPointSample(points.data(), n, c.scene_sa1_centers);
  const std::vector<float> centres = gatherPoints(points, g.sa1_centres);
  g.sa1_groups = ballQuery(points.data(), n, centres.data(), c.scene_sa1_centers,
                           static_cast<float>(c.scene_sa1_radius), c.scene_sa1_k);
  g.sa2_centres = farthestPointSample(centres.data(), c.scene_sa1_centers, c.scene_tokens);
  const std::vector<float> centres2 = gatherPoints(centres, g.sa2_centres);
  g.sa2_groups = ballQuery(centres.data(), c.scene_sa1_centers, centres2.data(), c.scene_tokens,
                           static_cast<float>(c.scene_sa2_radius), c.scene_sa2_k);
  return g;
}

namespace {

/// Splits `total` over bodies in proportion to `weights`, at least `minimum` each.
std::vector<int> apportion(const std::vector<double>& weights, int total, int minimum) {
  const int nb = static_cast<int>(weights.size());
  std::vector<int> out(static_cast<size_t>(nb), minimum);
  int left = total - minimum * nb;
  if (left < 0)
    throw Error("robot cloud: " + std::to_string(total) + " is fewer than " +
                std::to_string(minimum) + " per body for " + std::to_string(nb) + " bodies");
  const double sum = std::accumulate(weights.begin(), weights.end(), 0.0);
  std::vector<std::pair<double, int>> remainders;
  int given = 0;
  for (int b = 0; b < nb; ++b) {
    const double share = left * weights[static_cast<size_t>(b)] / sum;
    const int whole = static_cast<int>(share);
    out[static_cast<size_t>(b)] += whole;
    given += whole;
    remainders.push_back({share - whole, b});
  }
  std::sort(remainders.begin(), remainders.end(), [](auto a, auto b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (int i = 0; i < left - given; ++i)
    out[static_cast<size_t>(remainders[static_cast<size_t>(i) % remainders.size()].second)] += 1;
  return out;
}

}  // namespace

RobotCloud::RobotCloud(const RobotModel& robot, const ModelConfig& c, uint64_t seed)
    : robot_(&robot) {
  // One mesh per body (fixed-joint links folded into their body's frame).
  std::map<int, TriangleMesh> meshes;
  KinematicsData kd(robot);
  forwardKinematicsUnchecked(robot, kd, robot.neutralConfiguration());
  for (size_t l = 0; l < robot.links().size(); ++l) {
    const Link& link = robot.links()[l];
    if (link.collision.empty() || link.body < 0) continue;
    const Eigen::Isometry3d body_T_link =
        kd.base_T_link[static_cast<size_t>(link.body)].inverse() * kd.base_T_link[l];
    for (const PlacedShape& s : link.collision)
      appendTransformed(meshes[link.body], tessellate(s.shape, 16), body_T_link * s.parent_T_shape);
  }
  if (meshes.empty())
    throw Error(robot.source() +
                ": the robot has no collision geometry to sample a point cloud from");
  std::vector<int> bodies;
  std::vector<double> areas;
  for (const auto& [body, mesh] : meshes) {
    bodies.push_back(body);
    areas.push_back(std::max(1e-6, surfaceArea(mesh)));
  }
  const std::vector<int> n_points = apportion(areas, c.robot_points, std::max(c.robot_sa1_k, 4));
  const std::vector<int> n_sa1 = apportion(areas, c.robot_sa1_centers, 1);
  const std::vector<int> n_sa2 = apportion(areas, c.robot_tokens, 1);
  for (size_t b = 0; b < bodies.size(); ++b) {
    if (n_sa1[b] > n_points[b] || n_sa2[b] > n_sa1[b])
      throw Error("robot cloud: too few points or SA1 centres for body " +
                  robot.links()[static_cast<size_t>(bodies[b])].name);
    const std::vector<Eigen::Vector3f> pts = generator::sampleSurface(
        meshes[bodies[b]], n_points[b], deriveSeed(seed, {static_cast<uint64_t>(b)}));
    std::vector<float> flat(pts.size() * 3);
    for (size_t i = 0; i < pts.size(); ++i)
      for (int d = 0; d < 3; ++d) flat[3 * i + static_cast<size_t>(d)] = pts[i][d];
    const int64_t point_offset = static_cast<int64_t>(local_.size());
    const int64_t sa1_offset = static_cast<int64_t>(grouping_.sa1_centres.size());
    const std::vector<int64_t> c1 = farthestPointSample(flat.data(), n_points[b], n_sa1[b]);
    const std::vector<float> centres = gatherPoints(flat, c1);
    const std::vector<int64_t> g1 =
        ballQuery(flat.data(), n_points[b], centres.data(), n_sa1[b],
                  static_cast<float>(c.robot_sa1_radius), c.robot_sa1_k);
    const std::vector<int64_t> c2 = farthestPointSample(centres.data(), n_sa1[b], n_sa2[b]);
    const std::vector<float> centres2 = gatherPoints(centres, c2);
    const std::vector<int64_t> g2 =
        ballQuery(centres.data(), n_sa1[b], centres2.data(), n_sa2[b],
                  static_cast<float>(c.robot_sa2_radius), c.robot_sa2_k);
    for (int64_t i : c1) grouping_.sa1_centres.push_back(i + point_offset);
    for (int64_t i : g1) grouping_.sa1_groups.push_back(i + point_offset);
    for (int64_t i : c2) grouping_.sa2_centres.push_back(i + sa1_offset);
    for (int64_t i : g2) grouping_.sa2_groups.push_back(i + sa1_offset);
    local_.insert(local_.end(), pts.begin(), pts.end());
    link_.insert(link_.end(), pts.size(), bodies[b]);
  }
}

void RobotCloud::pointsAt(const Eigen::VectorXd& q, float* out) const {
  thread_local std::unique_ptr<KinematicsData> kd;
  if (!kd || kd->base_T_link.size() != robot_->links().size())
    kd = std::make_unique<KinematicsData>(*robot_);
  forwardKinematicsUnchecked(*robot_, *kd, q);
  for (size_t i = 0; i < local_.size(); ++i) {
    const Eigen::Vector3d p =
        kd->base_T_link[static_cast<size_t>(link_[i])] * local_[i].cast<double>();
    out[3 * i] = static_cast<float>(p.x());
    out[3 * i + 1] = static_cast<float>(p.y());
    out[3 * i + 2] = static_cast<float>(p.z());
  }
}

}  // namespace fmp::policy
