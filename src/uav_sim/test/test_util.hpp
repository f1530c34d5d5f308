// Shared helpers of the uav_sim_core gtests: hand-built layouts and episode drivers.
#pragma once

#include "uav_sim/layout.hpp"
#include "uav_sim/quadrotor.hpp"
#include "uav_sim/simulator.hpp"

#include <Eigen/Geometry>

namespace uav_sim {

// An episode in the bare corridor (walls and floor only), start (1.5, 0, 1.5) facing +x.
inline CustomEpisode emptyCorridor(const Eigen::Vector3d& start = Eigen::Vector3d(1.5, 0.0, 1.5),
                                   double yaw_rad = 0.0) {
  CustomEpisode ep;
  ep.start_m = start;
  ep.start_yaw_rad = yaw_rad;
  ep.goal_m = Eigen::Vector3d(28.5, 0.0, 1.5);
  return ep;
}

inline Obstacle box(double x, double y, double half_x, double half_y, double yaw = 0.0) {
  Obstacle o;
  o.shape = ObstacleShape::kBox;
  o.center_m = {x, y};
  o.half_extents_m = {half_x, half_y};
  o.yaw_rad = yaw;
  return o;
}

inline Obstacle cylinder(double x, double y, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kCylinder;
  o.center_m = {x, y};
  o.radius_m = radius;
  return o;
}

// Euler ZYX roll/pitch/yaw to a quaternion.
inline Eigen::Quaterniond rpy(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

}  // namespace uav_sim

namespace uav_sim {

// Steps with a constant setpoint until n steps ran or the episode ended; returns steps run.
inline int fly(Simulator& sim, const Setpoint& sp, int n) {
  for (int k = 0; k < n; ++k) {
    sim.setSetpoint(sp);
    if (sim.step().done()) return k + 1;
  }
  return n;
}

inline Eigen::Vector3d worldVelocity(const VehicleState& s) { return s.orientation * s.linear_velocity_body_mps; }

}  // namespace uav_sim
