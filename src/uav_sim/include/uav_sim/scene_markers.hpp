// What an episode looks like, as plain marker descriptions (ROS-free): the corridor (floor and
// side walls), the layout's static obstacles, the movers' lanes and positions, and the goal.
// uav_sim_node turns them into visualization_msgs (src/node/marker_conversion.hpp); the
// shapes and sizes follow world.cpp's ODE geoms, so what rviz shows is what the lidar sees.
// Positions are in the vehicle's odom frame (= map in this simulator); sizes are full extents
// as rviz takes them (a cylinder's x and y are its diameter, z its height).
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/layout.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace uav_sim {

enum class MarkerShape { kCube, kCylinder, kSphere, kLineList };

struct MarkerColor {
  float r = 1.0f;
  float g = 1.0f;
  float b = 1.0f;
  float a = 1.0f;
};

struct MarkerSpec {
  std::string ns;  // one of the k*Ns names below
  int id = 0;      // 0, 1, ... within ns
  MarkerShape shape = MarkerShape::kCube;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // centre (line list: origin)
  double yaw_rad = 0.0;                                  // about +z
  Eigen::Vector3d scale_m = Eigen::Vector3d::Ones();     // full extents; line list: x = width
  MarkerColor color;
  std::vector<Eigen::Vector3d> points_m;  // line list only: pairs of segment ends
};

// Marker namespaces: the scene (latched, once per episode) and the movers (per step).
inline constexpr const char* kCorridorNs = "corridor";    // id 0 floor, 1 right wall (-y), 2 left wall
inline constexpr const char* kObstacleNs = "obstacles";   // id i = layout.obstacles[i]
inline constexpr const char* kMoverLaneNs = "mover_lanes";// id 0: one segment per mover, along its lane
inline constexpr const char* kGoalNs = "goal";            // id 0: sphere of the goal radius
inline constexpr const char* kMoverNs = "movers";         // id i = layout.movers[i]

// Floor slab thickness of the drawing (the physics floor is a plane at z = 0).
constexpr double kFloorMarkerThickness_m = 0.02;

// Corridor, static obstacles, mover lanes (absent without movers) and the goal sphere, in that
// order. Obstacles stand on the floor and span world.height_m, as in the physics.
std::vector<MarkerSpec> sceneMarkers(const WorldParams& world, const Layout& layout,
                                     const Eigen::Vector3d& goal_m, double goal_radius_m);

// One full-height cylinder per mover at its current centre (Simulator::moverPositions_m()).
// Throws std::invalid_argument if the counts differ.
std::vector<MarkerSpec> moverMarkers(const WorldParams& world, const Layout& layout,
                                     const std::vector<Eigen::Vector2d>& positions_m);

}  // namespace uav_sim
