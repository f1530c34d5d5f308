// DESIGN 4.4 reward terms of one control step, each computed separately.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>

#include <limits>

namespace uav_sim {

struct RewardInputs {
  double prev_goal_distance_m = 0.0;   // d_{t-1}, as progressDistance measures it
  double goal_distance_m = 0.0;        // d_t
  double altitude_error_m = 0.0;       // |z_t - z_goal|
  double lateral_error_m = 0.0;        // |y_t - y_goal|
  // The scan's shortest true range (+inf: nothing hit, or the clearance cost is off).
  double nearest_return_m = std::numeric_limits<double>::infinity();
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();       // v_t
  Eigen::Vector3d prev_velocity_world_mps = Eigen::Vector3d::Zero();  // v_{t-1}
  bool collided = false;       // a new contact event this step
  bool reached_goal = false;
  bool crashed_or_out = false;
  bool terminated = false;     // potential 0 at terminal states
};

// The distance the progress term measures from the vehicle-to-goal offset (progress_mode).
double progressDistance(const RewardParams& params, const Eigen::Vector3d& offset_m);

// The near-goal shaping potential c * exp(-(d / w)^2) (RewardParams::goal_shaping_coeff).
double goalShapingPotential(const RewardParams& params, double distance_m);

RewardTerms computeReward(const RewardParams& params, const RewardInputs& in);

}  // namespace uav_sim
