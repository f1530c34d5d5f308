// Plain value types exchanged with the simulator core. SI units; frames per DESIGN 4.1:
// positions and orientations in <ns>/odom (identical to map in this simulator), body rates and
// velocities as named.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>

namespace uav_sim {

constexpr int kNumBeams = 360;

// Velocity setpoint in <ns>/base_stabilized (yaw-only frame), as MAVROS/PX4 take it.
struct Setpoint {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double vz_mps = 0.0;
  double yaw_rate_radps = 0.0;
};

struct VehicleState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();                 // base_link origin in odom
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();      // base_link in odom
  Eigen::Vector3d linear_velocity_body_mps = Eigen::Vector3d::Zero();   // in base_link
  Eigen::Vector3d angular_velocity_body_radps = Eigen::Vector3d::Zero();// in base_link
};

// Body-fixed 360-beam scan in <ns>/laser (= base_link orientation). REP-117: +inf where nothing
// is hit within range_max, -inf under range_min.
struct LidarScan {
  std::array<float, kNumBeams> ranges_m{};
  double angle_min_rad = -M_PI;
  double angle_increment_rad = 2.0 * M_PI / kNumBeams;
  double range_min_m = 0.06;
  double range_max_m = 5.0;
  double stamp_s = 0.0;  // simulator time at which the scan was taken
};

// Raw (unscaled) reward terms of one control step, DESIGN 4.4.
struct RewardTerms {
  double goal = 0.0;
  double collision = 0.0;
  double stability = 0.0;
  double smoothness = 0.0;
  double progress = 0.0;
  double total() const { return goal + collision + stability + smoothness + progress; }
};

// Outcome of one control step (the transition into the current observation).
struct StepInfo {
  uint32_t step = 0;  // index of the observation after this step; 0 right after reset
  RewardTerms reward;
  bool collided = false;      // a new contact event began in this step
  bool in_contact = false;    // any contact in any substep of this step
  bool crashed = false;
  bool reached_goal = false;
  bool out_of_bounds = false;
  bool terminated = false;    // crashed || reached_goal || out_of_bounds
  bool truncated = false;     // T_max reached without termination
  bool done() const { return terminated || truncated; }
};

struct EpisodeStart {
  uint32_t episode_id = 0;
  int layout_id = 0;
  uint64_t seed = 0;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0.0;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
};

}  // namespace uav_sim
