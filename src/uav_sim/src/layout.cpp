// Layout generation: static training layouts 0..5 (6..11 add movers), unseen layouts >= 100
// from a distinct generator and seed space. Every static layout is re-drawn until a grid search
// proves a path from the start zone to the goal zone for the inflated vehicle.
#include "uav_sim/layout.hpp"

#include "random.hpp"
#include "uav_sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <string>

namespace uav_sim {
namespace {

constexpr double kGridCell_m = 0.05;
constexpr double kObstacleGap_m = 0.1;   // between bounding circles of two static obstacles
constexpr double kMoverRadius_m = 0.3;
constexpr int kMaxLayoutAttempts = 2000;
constexpr uint64_t kStaticSalt = 0x5354415449430000ULL;   // seed spaces of the two generators
constexpr uint64_t kUnseenSalt = 0x554E5345454E0000ULL;
constexpr uint64_t kMoverSalt = 0x4D4F564552530000ULL;

struct ShapeRanges {
  double box_fraction;
  double box_half_min_m, box_half_max_m;
  double cyl_radius_min_m, cyl_radius_max_m;
  bool rotate_boxes;
};

ShapeRanges trainingRanges(int static_id) {
  // Each of the six training layouts has its own shape mix: 0 all boxes ... 5 all cylinders.
  return ShapeRanges{1.0 - static_id / 5.0, 0.2, 0.6, 0.2, 0.5, static_id % 2 == 1};
}

ShapeRanges unseenRanges(std::mt19937_64& rng) {
  // Wider size spread than training and always-rotated boxes: the policy has not seen these.
  return ShapeRanges{uniform(rng, 0.2, 0.8), 0.15, 0.75, 0.15, 0.6, true};
}

Obstacle drawObstacle(std::mt19937_64& rng, const ShapeRanges& ranges, const WorldParams& world) {
  Obstacle o;
  if (uniform01(rng) < ranges.box_fraction) {
    o.shape = ObstacleShape::kBox;
    o.half_extents_m = {uniform(rng, ranges.box_half_min_m, ranges.box_half_max_m),
                        uniform(rng, ranges.box_half_min_m, ranges.box_half_max_m)};
    o.yaw_rad = ranges.rotate_boxes ? uniform(rng, -M_PI / 2.0, M_PI / 2.0) : 0.0;
  } else {
    o.shape = ObstacleShape::kCylinder;
    o.radius_m = uniform(rng, ranges.cyl_radius_min_m, ranges.cyl_radius_max_m);
  }
  const double r = o.boundingRadius_m();
  const double x_lo = world.start_x_m + kClearZone_m + r;
  const double x_hi = world.goal_x_m - kClearZone_m - r;
  o.center_m = {uniform(rng, x_lo, x_hi), uniform(rng, -0.5 * world.width_m, 0.5 * world.width_m)};
  return o;
}

std::vector<Obstacle> drawStaticObstacles(std::mt19937_64& rng, const ShapeRanges& ranges,
                                          const WorldParams& world) {
  // Density is per m^2 of the whole corridor floor (the paper's D = 0.12 /m^2 ~ 14 in 30 x 4 m).
  const int count = static_cast<int>(std::lround(world.obstacle_density_per_m2 * world.length_m * world.width_m));
  std::vector<Obstacle> out;
  for (int k = 0; k < count; ++k) {
    for (int tries = 0; tries < 200; ++tries) {
      Obstacle o = drawObstacle(rng, ranges, world);
      const bool overlaps = std::any_of(out.begin(), out.end(), [&](const Obstacle& p) {
        return (p.center_m - o.center_m).norm() < p.boundingRadius_m() + o.boundingRadius_m() + kObstacleGap_m;
      });
      if (!overlaps) {
        out.push_back(o);
        break;
      }
    }
  }
  return out;
}

std::vector<Obstacle> generateStatic(uint64_t seed, bool unseen, int static_id,
                                     const WorldParams& world, double vehicle_radius_m) {
  std::mt19937_64 rng(mixSeed(seed));
  const Eigen::Vector2d from(world.start_x_m, 0.0);
  const Eigen::Vector2d to(world.goal_x_m, 0.0);
  for (int attempt = 0; attempt < kMaxLayoutAttempts; ++attempt) {
    const ShapeRanges ranges = unseen ? unseenRanges(rng) : trainingRanges(static_id);
    std::vector<Obstacle> obstacles = drawStaticObstacles(rng, ranges, world);
    if (hasFreePath(obstacles, world, vehicle_radius_m + kPathMargin_m, from, to)) return obstacles;
  }
  throw std::runtime_error("generateLayout: no layout with a free path for seed " + std::to_string(seed) +
                           " (obstacle density too high?)");
}

std::vector<MovingObstacle> generateMovers(uint64_t seed, const std::vector<Obstacle>& statics,
                                           const WorldParams& world) {
  std::mt19937_64 rng(mixSeed(seed ^ kMoverSalt));
  const double r = kMoverRadius_m;
  const double y_max = 0.5 * world.width_m - kMoverWallClearance_m - r;
  const double x_lo = world.start_x_m + kClearZone_m + r;
  const double x_hi = world.goal_x_m - kClearZone_m - r;
  std::vector<MovingObstacle> out;
  for (int k = 0; k < world.moving_obstacle_count; ++k) {
    MovingObstacle m{0.0, r, -y_max, y_max};
    // Prefer a lane that crosses no static obstacle and no other mover's lane; relax the static
    // rule, then the mover rule, when the corridor is too crowded for that.
    bool placed = false;
    for (int relax = 0; relax < 3 && !placed; ++relax) {
      for (int tries = 0; tries < 500 && !placed; ++tries) {
        m.x_m = uniform(rng, x_lo, x_hi);
        const bool hits_static = relax < 1 && std::any_of(statics.begin(), statics.end(), [&](const Obstacle& o) {
          return std::abs(o.center_m.x() - m.x_m) < o.boundingRadius_m() + r + kObstacleGap_m;
        });
        const bool hits_mover = relax < 2 && std::any_of(out.begin(), out.end(), [&](const MovingObstacle& p) {
          return std::abs(p.x_m - m.x_m) < p.radius_m + r + kObstacleGap_m;
        });
        placed = !hits_static && !hits_mover;
      }
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace

double Obstacle::boundingRadius_m() const {
  return shape == ObstacleShape::kBox ? half_extents_m.norm() : radius_m;
}

double Obstacle::signedDistance_m(const Eigen::Vector2d& point_m) const {
  const Eigen::Vector2d d = point_m - center_m;
  if (shape == ObstacleShape::kCylinder) return d.norm() - radius_m;
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector2d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  const Eigen::Vector2d q = local.cwiseAbs() - half_extents_m;
  return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0);
}

bool isValidLayout(int layout_id) {
  return (layout_id >= 0 && layout_id < kFirstDynamicLayout + kNumStaticLayouts) ||
         layout_id >= kFirstUnseenLayout;
}

bool isDynamicLayout(int layout_id) {
  if (layout_id >= kFirstUnseenLayout) return (layout_id - kFirstUnseenLayout) % 2 == 1;
  return layout_id >= kFirstDynamicLayout && layout_id < kFirstDynamicLayout + kNumStaticLayouts;
}

Layout generateLayout(int layout_id, const WorldParams& world, double vehicle_radius_m) {
  if (!isValidLayout(layout_id)) {
    throw std::invalid_argument("invalid layout id " + std::to_string(layout_id));
  }
  Layout layout;
  layout.id = layout_id;
  if (layout_id >= kFirstUnseenLayout) {
    layout.obstacles = generateStatic(kUnseenSalt + static_cast<uint64_t>(layout_id), true, 0, world,
                                      vehicle_radius_m);
  } else {
    const int static_id = layout_id % kNumStaticLayouts;
    layout.obstacles = generateStatic(kStaticSalt + static_cast<uint64_t>(static_id), false, static_id,
                                      world, vehicle_radius_m);
  }
  if (isDynamicLayout(layout_id)) {
    layout.movers = generateMovers(static_cast<uint64_t>(layout_id), layout.obstacles, world);
  }
  return layout;
}

bool hasFreePath(const std::vector<Obstacle>& obstacles, const WorldParams& world, double inflate_m,
                 const Eigen::Vector2d& from_m, const Eigen::Vector2d& to_m) {
  const int nx = static_cast<int>(std::ceil(world.length_m / kGridCell_m));
  const int ny = static_cast<int>(std::ceil(world.width_m / kGridCell_m));
  auto cellCenter = [&](int ix, int iy) {
    return Eigen::Vector2d((ix + 0.5) * kGridCell_m, -0.5 * world.width_m + (iy + 0.5) * kGridCell_m);
  };
  auto toCell = [&](const Eigen::Vector2d& p, int& ix, int& iy) {
    ix = static_cast<int>(std::floor(p.x() / kGridCell_m));
    iy = static_cast<int>(std::floor((p.y() + 0.5 * world.width_m) / kGridCell_m));
    return ix >= 0 && ix < nx && iy >= 0 && iy < ny;
  };
  std::vector<char> free(static_cast<size_t>(nx) * ny, 0);
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      const Eigen::Vector2d c = cellCenter(ix, iy);
      bool ok = std::abs(c.y()) <= 0.5 * world.width_m - inflate_m;
      for (size_t k = 0; ok && k < obstacles.size(); ++k) ok = obstacles[k].signedDistance_m(c) > inflate_m;
      free[static_cast<size_t>(ix) * ny + iy] = ok;
    }
  }
  int sx, sy, gx, gy;
  if (!toCell(from_m, sx, sy) || !toCell(to_m, gx, gy)) return false;
  const size_t start = static_cast<size_t>(sx) * ny + sy;
  const size_t goal = static_cast<size_t>(gx) * ny + gy;
  if (!free[start] || !free[goal]) return false;
  std::vector<char> seen(free.size(), 0);
  std::deque<size_t> queue{start};
  seen[start] = 1;
  while (!queue.empty()) {
    const size_t cur = queue.front();
    queue.pop_front();
    if (cur == goal) return true;
    const int ix = static_cast<int>(cur / ny), iy = static_cast<int>(cur % ny);
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int jx = ix + dx[k], jy = iy + dy[k];
      if (jx < 0 || jx >= nx || jy < 0 || jy >= ny) continue;
      const size_t next = static_cast<size_t>(jx) * ny + jy;
      if (free[next] && !seen[next]) {
        seen[next] = 1;
        queue.push_back(next);
      }
    }
  }
  return false;
}

}  // namespace uav_sim
