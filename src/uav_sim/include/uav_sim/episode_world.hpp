// The world parameters that may change between episodes of one Simulator (a running node's
// dynamic_reconfigure, a training curriculum): the static obstacles' density, the movers' count
// and speed on dynamic layouts, the lidar's range noise. Simulator::setEpisodeWorldParams takes
// them from the next reset() on; the limits below bound them there and in the configuration.
#pragma once

#include "uav_sim/config.hpp"

namespace uav_sim {

struct EpisodeWorldParams {
  double obstacle_density_per_m2 = 0.05;   // WorldParams::obstacle_density_per_m2
  int moving_obstacle_count = 6;           // WorldParams::moving_obstacle_count
  double moving_obstacle_speed_mps = 1.0;  // WorldParams::moving_obstacle_speed_mps
  double lidar_noise_sd_m = 0.01;          // LidarParams::noise_sd_m
};

// Inclusive ranges. 0.2 obstacles/m^2 (24 in the 30 x 4 m corridor, twice the paper's 0.12)
// still leaves every layout a free path (test_episode_world); a mover faster than the action's
// 3 m/s cannot be escaped; noise beyond 0.2 m (4 % of the 5 m range) hides the obstacles.
constexpr double kMaxObstacleDensity_per_m2 = 0.2;
constexpr int kMaxMovingObstacles = 20;
constexpr double kMaxMoverSpeed_mps = 3.0;
constexpr double kMaxLidarNoiseSd_m = 0.2;

// The episode world parameters a configuration holds.
EpisodeWorldParams episodeWorldParams(const SimConfig& config);

// Throws std::invalid_argument naming the first field outside its range (NaN included), with
// its value and the range.
void validateEpisodeWorldParams(const EpisodeWorldParams& params);

}  // namespace uav_sim
