// Plain marker descriptions of an episode's scene, from the same numbers as world.cpp's geoms.
#include "uav_sim/scene_markers.hpp"

#include "uav_sim/world.hpp"

#include <stdexcept>
#include <string>

namespace uav_sim {
namespace {

constexpr MarkerColor kFloorColor{0.55f, 0.55f, 0.55f, 1.0f};
constexpr MarkerColor kWallColor{0.7f, 0.7f, 0.75f, 0.35f};
constexpr MarkerColor kObstacleColor{0.85f, 0.5f, 0.15f, 0.9f};
constexpr MarkerColor kMoverColor{0.85f, 0.1f, 0.1f, 0.9f};
constexpr MarkerColor kLaneColor{0.85f, 0.1f, 0.1f, 0.6f};
constexpr MarkerColor kGoalColor{0.1f, 0.8f, 0.2f, 0.6f};
constexpr double kLaneLineWidth_m = 0.04;

MarkerSpec marker(const char* ns, int id, MarkerShape shape, const MarkerColor& color) {
  MarkerSpec m;
  m.ns = ns;
  m.id = id;
  m.shape = shape;
  m.color = color;
  return m;
}

MarkerSpec obstacleMarker(const Obstacle& o, int id, double height_m) {
  const bool box = o.shape == ObstacleShape::kBox;
  MarkerSpec m = marker(kObstacleNs, id, box ? MarkerShape::kCube : MarkerShape::kCylinder, kObstacleColor);
  m.position_m = Eigen::Vector3d(o.center_m.x(), o.center_m.y(), 0.5 * height_m);
  if (box) {
    m.yaw_rad = o.yaw_rad;
    m.scale_m = Eigen::Vector3d(2.0 * o.half_extents_m.x(), 2.0 * o.half_extents_m.y(), height_m);
  } else {
    m.scale_m = Eigen::Vector3d(2.0 * o.radius_m, 2.0 * o.radius_m, height_m);
  }
  return m;
}

}  // namespace

std::vector<MarkerSpec> sceneMarkers(const WorldParams& world, const Layout& layout,
                                     const Eigen::Vector3d& goal_m, double goal_radius_m) {
  std::vector<MarkerSpec> out;
  out.reserve(layout.obstacles.size() + 5);
  const double h = world.height_m;

  MarkerSpec floor = marker(kCorridorNs, 0, MarkerShape::kCube, kFloorColor);
  floor.position_m = Eigen::Vector3d(0.5 * world.length_m, 0.0, -0.5 * kFloorMarkerThickness_m);
  floor.scale_m = Eigen::Vector3d(world.length_m, world.width_m + 2.0 * kWallThickness_m, kFloorMarkerThickness_m);
  out.push_back(floor);
  int wall_id = 1;
  for (const double side : {-1.0, 1.0}) {
    MarkerSpec wall = marker(kCorridorNs, wall_id++, MarkerShape::kCube, kWallColor);
    wall.position_m = Eigen::Vector3d(0.5 * world.length_m, side * 0.5 * (world.width_m + kWallThickness_m), 0.5 * h);
    wall.scale_m = Eigen::Vector3d(world.length_m, kWallThickness_m, h);
    out.push_back(wall);
  }

  for (size_t i = 0; i < layout.obstacles.size(); ++i) {
    out.push_back(obstacleMarker(layout.obstacles[i], static_cast<int>(i), h));
  }

  if (!layout.movers.empty()) {
    MarkerSpec lanes = marker(kMoverLaneNs, 0, MarkerShape::kLineList, kLaneColor);
    lanes.scale_m = Eigen::Vector3d(kLaneLineWidth_m, 0.0, 0.0);
    for (const MovingObstacle& mv : layout.movers) {
      lanes.points_m.emplace_back(mv.x_m, mv.y_min_m, 0.0);
      lanes.points_m.emplace_back(mv.x_m, mv.y_max_m, 0.0);
    }
    out.push_back(lanes);
  }

  MarkerSpec goal = marker(kGoalNs, 0, MarkerShape::kSphere, kGoalColor);
  goal.position_m = goal_m;
  goal.scale_m = Eigen::Vector3d::Constant(2.0 * goal_radius_m);
  out.push_back(goal);
  return out;
}

std::vector<MarkerSpec> moverMarkers(const WorldParams& world, const Layout& layout,
                                     const std::vector<Eigen::Vector2d>& positions_m) {
  if (positions_m.size() != layout.movers.size()) {
    throw std::invalid_argument("moverMarkers: " + std::to_string(positions_m.size()) + " positions for " +
                                std::to_string(layout.movers.size()) + " movers");
  }
  std::vector<MarkerSpec> out;
  out.reserve(positions_m.size());
  for (size_t i = 0; i < positions_m.size(); ++i) {
    MarkerSpec m = marker(kMoverNs, static_cast<int>(i), MarkerShape::kCylinder, kMoverColor);
    const double d = 2.0 * layout.movers[i].radius_m;
    m.position_m = Eigen::Vector3d(positions_m[i].x(), positions_m[i].y(), 0.5 * world.height_m);
    m.scale_m = Eigen::Vector3d(d, d, world.height_m);
    out.push_back(m);
  }
  return out;
}

}  // namespace uav_sim
