// dynamic_reconfigure of uav_sim_node: ~world (obstacle density, mover count and speed) and
// ~lidar (noise), named as in config/uav_sim.yaml. It only translates a request into
// Simulator::setEpisodeWorldParams (through `apply`), which takes it from the next episode. A
// value the core refuses (std::invalid_argument; dynamic_reconfigure clamps to the .cfg ranges,
// but lets NaN through) is answered with the previous configuration and a warning, and nothing
// changes. Runs on the node's one callback queue, like every other callback.
#pragma once

#include "uav_sim/episode_world.hpp"

#include <boost/thread/recursive_mutex.hpp>
#include <dynamic_reconfigure/server.h>
#include <ros/node_handle.h>
#include <uav_sim/SimLidarConfig.h>
#include <uav_sim/SimWorldConfig.h>

#include <functional>

namespace uav_sim {

class SimReconfigure {
 public:
  using Apply = std::function<void(const EpisodeWorldParams&)>;  // throws std::invalid_argument

  // Serves pnh/world and pnh/lidar starting from `configured` (the YAML's values). Throws
  // std::logic_error if the .cfg ranges are not episode_world.hpp's.
  SimReconfigure(const ros::NodeHandle& pnh, const EpisodeWorldParams& configured, Apply apply);

 private:
  void onWorld(SimWorldConfig& config, uint32_t level);
  void onLidar(SimLidarConfig& config, uint32_t level);
  // Applies `next`; false (warned) if the core refused it.
  bool tryApply(const EpisodeWorldParams& next);
  void fill(SimWorldConfig& config) const;
  void fill(SimLidarConfig& config) const;

  EpisodeWorldParams current_;  // the last accepted parameters
  Apply apply_;
  boost::recursive_mutex world_mutex_, lidar_mutex_;
  dynamic_reconfigure::Server<SimWorldConfig> world_server_;
  dynamic_reconfigure::Server<SimLidarConfig> lidar_server_;
};

}  // namespace uav_sim
