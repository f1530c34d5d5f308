// Fills the core's SimConfig and the node's own settings from ROS parameters, keeping ROS
// parameter parsing out of uav_sim_core (rotors_simulator style). Every parameter is optional:
// an absent one keeps the default of config.hpp, so a bare `rosrun uav_sim uav_sim_node` works.
#pragma once

#include "uav_sim/config.hpp"

#include <ros/node_handle.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace uav_sim {

enum class SimMode { kRealtime, kLockstep };

struct NodeParams {
  SimMode mode = SimMode::kRealtime;
  std::vector<int> layouts{0};   // auto-reset cycles through these
  uint64_t seed = 1;             // first seed of the node's own sequence (seed, seed + 1, ...)
  bool auto_reset = true;
  std::string frame_prefix;      // empty: the node's namespace without the leading slash
  // Several vehicles in this process (one Simulator each), as namespaces relative to the node's;
  // empty: one vehicle in the node's namespace. Their frames carry the resolved namespace.
  std::vector<std::string> vehicles;
  double status_period_s = 10.0; // wall-clock period of the counters log line
  bool viz = true;               // ~viz/enabled: the rviz topics viz/scene, viz/movers, viz/path
  double viz_max_rate_hz = 20.0; // ~viz/max_rate_hz: wall-clock cap of viz/movers and viz/path
  // ~scan/beams, ~scan/fov_deg: `scan` as another lidar's layout (a real vehicle's sensor, e.g.
  // 720 over 270), beams spread over fov_deg centred on x with both ends (ray_lidar.hpp);
  // 0 beams: the simulator's own 360-beam scan.
  int scan_beams = 0;
  double scan_fov_deg = 360.0;
  bool publish_episode = true;   // ~publish_episode false: no `episode` topic, as on a real vehicle
};

// Parameter names mirror the struct fields of config.hpp: `~physics_rate_hz`,
// `~vehicle/mass_kg`, `~controller/action_vx_max_mps`, `~reward/t_max_steps`, ...
// Throws std::invalid_argument naming the parameter if one has the wrong type or sign.
SimConfig readSimConfig(const ros::NodeHandle& pnh);
NodeParams readNodeParams(const ros::NodeHandle& pnh);

// Every SimConfig parameter as (name relative to ~, value), in config.hpp order.
std::vector<std::pair<std::string, double>> simConfigParams(const SimConfig& config);

// Names under pnh's namespace that neither reader knows (typos in a YAML file), relative to it:
// uav_nav_ros::unknownParams over the readers' names.
std::vector<std::string> unknownParams(const ros::NodeHandle& pnh);

}  // namespace uav_sim
