#include "sim_reconfigure.hpp"

#include <ros/console.h>

#include <stdexcept>
#include <utility>

namespace uav_sim {
namespace {

void checkRanges() {
  const SimWorldConfig& wmin = SimWorldConfig::__getMin__();
  const SimWorldConfig& wmax = SimWorldConfig::__getMax__();
  const SimLidarConfig& lmin = SimLidarConfig::__getMin__();
  const SimLidarConfig& lmax = SimLidarConfig::__getMax__();
  if (wmin.obstacle_density_per_m2 != 0.0 || wmax.obstacle_density_per_m2 != kMaxObstacleDensity_per_m2 ||
      wmin.moving_obstacle_count != 0 || wmax.moving_obstacle_count != kMaxMovingObstacles ||
      wmin.moving_obstacle_speed_mps != 0.0 || wmax.moving_obstacle_speed_mps != kMaxMoverSpeed_mps ||
      lmin.noise_sd_m != 0.0 || lmax.noise_sd_m != kMaxLidarNoiseSd_m) {
    throw std::logic_error("cfg/SimWorld.cfg or cfg/SimLidar.cfg ranges differ from uav_sim/episode_world.hpp");
  }
}

}  // namespace

SimReconfigure::SimReconfigure(const ros::NodeHandle& pnh, const EpisodeWorldParams& configured, Apply apply)
    : current_(configured),
      apply_(std::move(apply)),
      world_server_(world_mutex_, ros::NodeHandle(pnh, "world")),
      lidar_server_(lidar_mutex_, ros::NodeHandle(pnh, "lidar")) {
  checkRanges();
  // The servers start from the YAML's values (already validated by the Simulator), then the
  // first callback applies them again, which changes nothing.
  SimWorldConfig world = SimWorldConfig::__getDefault__();
  fill(world);
  world_server_.updateConfig(world);
  SimLidarConfig lidar = SimLidarConfig::__getDefault__();
  fill(lidar);
  lidar_server_.updateConfig(lidar);
  world_server_.setCallback([this](SimWorldConfig& c, uint32_t level) { onWorld(c, level); });
  lidar_server_.setCallback([this](SimLidarConfig& c, uint32_t level) { onLidar(c, level); });
}

void SimReconfigure::onWorld(SimWorldConfig& config, uint32_t) {
  EpisodeWorldParams next = current_;
  next.obstacle_density_per_m2 = config.obstacle_density_per_m2;
  next.moving_obstacle_count = config.moving_obstacle_count;
  next.moving_obstacle_speed_mps = config.moving_obstacle_speed_mps;
  if (!tryApply(next)) fill(config);  // the server answers and publishes the previous values
}

void SimReconfigure::onLidar(SimLidarConfig& config, uint32_t) {
  EpisodeWorldParams next = current_;
  next.lidar_noise_sd_m = config.noise_sd_m;
  if (!tryApply(next)) fill(config);
}

bool SimReconfigure::tryApply(const EpisodeWorldParams& next) {
  try {
    apply_(next);
  } catch (const std::invalid_argument& e) {
    ROS_WARN("uav_sim: reconfigure refused: %s; nothing changed", e.what());
    return false;
  }
  const EpisodeWorldParams& c = current_;
  if (next.obstacle_density_per_m2 != c.obstacle_density_per_m2 ||
      next.moving_obstacle_count != c.moving_obstacle_count ||
      next.moving_obstacle_speed_mps != c.moving_obstacle_speed_mps || next.lidar_noise_sd_m != c.lidar_noise_sd_m) {
    ROS_INFO("uav_sim: reconfigured, from the next episode: obstacle density %g /m^2, %d movers at %g m/s, "
             "lidar noise %g m",
             next.obstacle_density_per_m2, next.moving_obstacle_count, next.moving_obstacle_speed_mps,
             next.lidar_noise_sd_m);
  }
  current_ = next;
  return true;
}

void SimReconfigure::fill(SimWorldConfig& config) const {
  config.obstacle_density_per_m2 = current_.obstacle_density_per_m2;
  config.moving_obstacle_count = current_.moving_obstacle_count;
  config.moving_obstacle_speed_mps = current_.moving_obstacle_speed_mps;
}

void SimReconfigure::fill(SimLidarConfig& config) const { config.noise_sd_m = current_.lidar_noise_sd_m; }

}  // namespace uav_sim
