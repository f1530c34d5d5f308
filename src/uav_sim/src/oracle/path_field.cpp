#include "oracle/path_field.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace uav_sim {
namespace oracle {
namespace {

// Crossing a cell inside radius + margin costs up to this many times its length: the path
// keeps its margin where the corridor allows and squeezes through where it must.
constexpr double kNearCostFactor = 4.0;

}  // namespace

void PathField::build(const Layout& layout, const WorldParams& world, const Eigen::Vector2d& goal_m,
                      const PathFieldParams& params) {
  params_ = params;
  cell_ = params.cell_m;
  inv_cell_ = 1.0 / cell_;
  x0_ = 0.0;
  y0_ = -0.5 * world.width_m;
  nx_ = static_cast<int>(std::ceil(world.length_m / cell_));
  ny_ = static_cast<int>(std::ceil(world.width_m / cell_));
  goal_ = goal_m;
  const size_t n = static_cast<size_t>(nx_) * static_cast<size_t>(ny_);

  clearance_.assign(n, 0.0f);
  for (int i = 0; i < static_cast<int>(n); ++i) {
    const Eigen::Vector2d c = centre(i);
    // Side walls and the open ends (leaving through an end ends the episode).
    double d = std::min({0.5 * world.width_m - std::abs(c.y()), c.x(), world.length_m - c.x()});
    for (const Obstacle& o : layout.obstacles) d = std::min(d, o.signedDistance_m(c));
    clearance_[static_cast<size_t>(i)] = static_cast<float>(d);
  }

  // Dijkstra from the goal cell, 8-connected.
  const double r = params.vehicle_radius_m;
  auto weight = [&](int i) {
    const double c = clearance_[static_cast<size_t>(i)];
    if (c < r + 0.01) return -1.0;  // the vehicle does not fit
    return 1.0 + kNearCostFactor * std::max(0.0, r + params.margin_m - c) / params.margin_m;
  };
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> parent(n, -1);
  const int gi = cellOf(goal_m.x(), goal_m.y());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  if (gi >= 0) {
    dist[static_cast<size_t>(gi)] = 0.0;
    open.push({0.0, gi});
  }
  const int dx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  const int dy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[static_cast<size_t>(i)]) continue;
    const double wi = std::max(weight(i), 1.0);
    const int ix = i / ny_, iy = i % ny_;
    for (int k = 0; k < 8; ++k) {
      const int jx = ix + dx[k], jy = iy + dy[k];
      if (jx < 0 || jx >= nx_ || jy < 0 || jy >= ny_) continue;
      const int j = jx * ny_ + jy;
      const double wj = weight(j);
      if (wj < 0.0) continue;
      const double step = (k < 4 ? 1.0 : M_SQRT2) * cell_ * 0.5 * (wi + wj);
      if (d + step < dist[static_cast<size_t>(j)]) {
        dist[static_cast<size_t>(j)] = d + step;
        parent[static_cast<size_t>(j)] = i;
        open.push({d + step, j});
      }
    }
  }

  distance_.assign(n, 0.0f);
  direction_.assign(n, Eigen::Vector2f::Zero());
  for (int i = 0; i < static_cast<int>(n); ++i) {
    const Eigen::Vector2d c = centre(i);
    const auto s = static_cast<size_t>(i);
    if (!std::isfinite(dist[s])) {
      distance_[s] = static_cast<float>(kUnreachable_m + (goal_m - c).norm());
      direction_[s] = (goal_m - c).normalized().cast<float>();
      continue;
    }
    distance_[s] = static_cast<float>(dist[s]);
    // Walk up the parent chain to the point lookahead_m away (or the goal).
    int a = i;
    while (parent[static_cast<size_t>(a)] >= 0 && (centre(a) - c).norm() < params.lookahead_m) {
      a = parent[static_cast<size_t>(a)];
    }
    const Eigen::Vector2d target = parent[static_cast<size_t>(a)] < 0 ? goal_m : centre(a);
    const Eigen::Vector2d d = target - c;
    direction_[s] = d.norm() > 1e-6 ? Eigen::Vector2f(d.normalized().cast<float>()) : Eigen::Vector2f::Zero();
  }
}

double PathField::distanceToGoal(double x, double y) const {
  const int i = cellOf(x, y);
  if (i < 0) return kUnreachable_m + (goal_ - Eigen::Vector2d(x, y)).norm();
  return distance_[static_cast<size_t>(i)];
}

Eigen::Vector2d PathField::direction(double x, double y) const {
  const Eigen::Vector2d p(x, y);
  const Eigen::Vector2d to_goal = goal_ - p;
  const double d = to_goal.norm();
  if (d < params_.lookahead_m) return d > 1e-6 ? Eigen::Vector2d(to_goal / d) : Eigen::Vector2d::Zero();
  const int i = cellOf(x, y);
  if (i < 0) return to_goal / d;
  return direction_[static_cast<size_t>(i)].cast<double>();
}

}  // namespace oracle
}  // namespace uav_sim
