// The oracle's static map of one episode on a fine floor grid: the clearance from every cell
// centre to the nearest static obstacle, side wall or open end, and the grid path to the goal
// (Dijkstra from the goal over the cells the vehicle fits in, slowed near obstacles), kept as
// the remaining path length and a unit direction along the path per cell.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/layout.hpp"

#include <Eigen/Core>

#include <vector>

namespace uav_sim {
namespace oracle {

struct PathFieldParams {
  double cell_m = 0.05;
  double vehicle_radius_m = 0.3;
  double margin_m = 0.12;     // path cells closer than radius + margin cost more to cross
  double lookahead_m = 0.6;   // a cell's direction points at the path this far ahead
};

class PathField {
 public:
  void build(const Layout& layout, const WorldParams& world, const Eigen::Vector2d& goal_m,
             const PathFieldParams& params);

  // Clearance (m) of the nearest cell centre; outside the grid -1 (out of the corridor).
  double clearance(double x, double y) const {
    const int i = cellOf(x, y);
    return i < 0 ? -1.0 : clearance_[static_cast<size_t>(i)];
  }
  // Remaining path length (m) to the goal from the nearest cell; cells the path cannot reach
  // get kUnreachable_m plus the straight-line distance.
  double distanceToGoal(double x, double y) const;
  // Unit direction along the path at the nearest cell (straight at the goal near it).
  Eigen::Vector2d direction(double x, double y) const;

  static constexpr double kUnreachable_m = 100.0;

 private:
  int cellOf(double x, double y) const {
    const int ix = static_cast<int>((x - x0_) * inv_cell_);
    const int iy = static_cast<int>((y - y0_) * inv_cell_);
    if (x < x0_ || y < y0_ || ix >= nx_ || iy >= ny_) return -1;
    return ix * ny_ + iy;
  }
  Eigen::Vector2d centre(int i) const {
    return Eigen::Vector2d(x0_ + (i / ny_ + 0.5) * cell_, y0_ + (i % ny_ + 0.5) * cell_);
  }

  PathFieldParams params_;
  double cell_ = 0.05, inv_cell_ = 20.0, x0_ = 0.0, y0_ = -2.0;
  int nx_ = 0, ny_ = 0;
  Eigen::Vector2d goal_ = Eigen::Vector2d::Zero();
  std::vector<float> clearance_;
  std::vector<float> distance_;
  std::vector<Eigen::Vector2f> direction_;
};

}  // namespace oracle
}  // namespace uav_sim
