// An episode's start and goal, drawn from its seed: the task's (start at start_x_m, goal at
// goal_x_m, both y in [-kEndpointJitterY_m, kEndpointJitterY_m], at start_altitude_m) and the
// training-distribution options of WorldParams (goal jitter in x and z, random starts).
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/layout.hpp"

#include <Eigen/Core>

#include <random>
#include <stdexcept>

namespace uav_sim {

struct Endpoints {
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
};

// Clearance from a random start to every static obstacle's footprint, beyond the vehicle's radius.
constexpr double kRandomStartClearance_m = 0.3;
// A random start lies at least this far before the goal (in x).
constexpr double kRandomStartGoalGap_m = 1.0;

// Throws std::invalid_argument when the options would put a goal outside the clear zone or the
// flight volume, or the fraction is outside [0, 1].
void validateEndpointOptions(const WorldParams& world);

// The options off, the draws are the task's, bit for bit (the extra draws come after them).
Endpoints drawEndpoints(std::mt19937_64& rng, const Layout& layout, const WorldParams& world,
                        double vehicle_radius_m);

}  // namespace uav_sim
