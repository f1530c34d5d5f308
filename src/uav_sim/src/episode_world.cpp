#include "uav_sim/episode_world.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

namespace uav_sim {
namespace {

template <typename T>
void checkRange(const char* name, T value, T max) {
  // Written so that NaN fails: it compares false with everything.
  if (value >= T(0) && value <= max) return;
  std::ostringstream s;
  s << name << " must be in [0, " << max << "], got " << value;
  throw std::invalid_argument(s.str());
}

}  // namespace

EpisodeWorldParams episodeWorldParams(const SimConfig& config) {
  EpisodeWorldParams p;
  p.obstacle_density_per_m2 = config.world.obstacle_density_per_m2;
  p.moving_obstacle_count = config.world.moving_obstacle_count;
  p.moving_obstacle_speed_mps = config.world.moving_obstacle_speed_mps;
  p.lidar_noise_sd_m = config.lidar.noise_sd_m;
  return p;
}

void validateEpisodeWorldParams(const EpisodeWorldParams& p) {
  checkRange("obstacle_density_per_m2", p.obstacle_density_per_m2, kMaxObstacleDensity_per_m2);
  checkRange("moving_obstacle_count", p.moving_obstacle_count, kMaxMovingObstacles);
  checkRange("moving_obstacle_speed_mps", p.moving_obstacle_speed_mps, kMaxMoverSpeed_mps);
  checkRange("lidar_noise_sd_m", p.lidar_noise_sd_m, kMaxLidarNoiseSd_m);
}

}  // namespace uav_sim
