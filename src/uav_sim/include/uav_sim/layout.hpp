// Corridor layouts: the obstacle lists of the static, dynamic and unseen families, generated
// deterministically from the layout id, and the grid search that proves a free path exists.
#pragma once

#include "uav_sim/config.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace uav_sim {

enum class ObstacleShape { kBox, kCylinder };

// A static obstacle standing on the floor and spanning the full corridor height.
struct Obstacle {
  ObstacleShape shape = ObstacleShape::kBox;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_extents_m = Eigen::Vector2d::Zero();  // box only (local x, y)
  double radius_m = 0.0;                                      // cylinder only
  double yaw_rad = 0.0;                                       // box only
  double boundingRadius_m() const;
  // Signed distance from a point in the floor plane to the obstacle's footprint (< 0 inside).
  double signedDistance_m(const Eigen::Vector2d& point_m) const;
};

// A full-height cylinder that moves along y at x_m, bouncing between y_min_m and y_max_m.
struct MovingObstacle {
  double x_m = 0.0;
  double radius_m = 0.3;
  double y_min_m = 0.0;
  double y_max_m = 0.0;
};

struct Layout {
  int id = -1;  // -1 for a hand-built layout
  std::vector<Obstacle> obstacles;
  std::vector<MovingObstacle> movers;
};

// Layout families (see simulator.hpp for the id ranges). Dynamic: 6..11 and odd unseen ids.
bool isDynamicLayout(int layout_id);

// Clearance kept between the vehicle's collision sphere and obstacles along the guaranteed path.
constexpr double kPathMargin_m = 0.1;
// Obstacle-free zones at both ends: x in [0, start_x + kClearZone_m] and [goal_x - kClearZone_m, L].
constexpr double kClearZone_m = 1.5;
// Start and goal y are drawn per episode seed from [-kEndpointJitterY_m, +kEndpointJitterY_m].
constexpr double kEndpointJitterY_m = 1.0;
// Moving obstacles stop this far from each wall (the paper's "minimum clearance of 0.4 m").
constexpr double kMoverWallClearance_m = 0.4;

// Throws std::invalid_argument for an invalid id. Same id and params -> identical layout.
Layout generateLayout(int layout_id, const WorldParams& world, double vehicle_radius_m);

// 2-D grid search (cell 0.05 m) over the floor plan with every static obstacle and wall inflated
// by inflate_m: true if from_m and to_m are connected.
bool hasFreePath(const std::vector<Obstacle>& obstacles, const WorldParams& world, double inflate_m,
                 const Eigen::Vector2d& from_m, const Eigen::Vector2d& to_m);

}  // namespace uav_sim
