// Reads policy_node's private parameters (config/policy_node.yaml) into a plain struct, keeping
// ROS parameter parsing out of the node class and the core (rotors_simulator style).
#pragma once

#include "uav_nav_lcm/envelope.hpp"

#include <ros/node_handle.h>

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dual_memory_policy {
namespace node {

enum class PolicyMode { kDeterministic, kExplore };

const char* modeName(PolicyMode mode);

struct PolicyNodeParams {
  std::string weights;                        // ~weights: required unless ~stream
  PolicyMode mode = PolicyMode::kDeterministic;
  bool enabled = false;                       // publish only after ~enable (real vehicles)
  double action_scale = 1.0;                  // (0, 1]: published setpoint = the policy's x this
  bool zero_when_disabled = false;            // while disabled publish zero setpoints (PX4 OFFBOARD)
  std::optional<Eigen::Vector3d> goal_map_m;  // ~goal [x, y, z] in map: used without `episode`
  double sensor_timeout_s = 0.25;             // ROS time without scan or odom -> zero setpoint
  std::string frame_prefix;                   // empty: the namespace without the leading slash
  uint64_t seed = 0;                          // explore sampler; 0 draws one from the OS
  double diagnostics_period_s = 1.0;          // wall clock
  int latency_window = 200;                   // ticks in the latency statistics
  double overrun_threshold_s = 0.05;          // a tick slower than this is an overrun
  // Answer no scan before the first `episode` message (always so with ~stream): in lockstep the
  // simulator re-publishes step 0 until answered, so no step is flown without its episode's
  // memory reset even if the episode topic connects after the scan (launch/eval.launch).
  bool wait_for_episode = false;
  // Training producer (explore mode only, docs/training_ros.md): rollout chunks over LCM,
  // weights and step quotas from the trainer's announces.
  bool stream = false;
  std::string lcm_url = uav_nav_lcm::kDefaultUrl;
  std::string lcm_channel_prefix = uav_nav_lcm::kDefaultPrefix;
  std::string lcm_key_file = DMP_DEFAULT_LCM_KEY_FILE;  // the repository's config/lcm_hmac.key
  int64_t producer_id = 100;                  // distinct per producer of one trainer
};

// Throws std::invalid_argument naming the parameter if one is missing (weights, unless
// streaming), has the wrong type or is out of range, or if stream is set without explore mode
// (or with an action_scale other than 1).
PolicyNodeParams readPolicyNodeParams(const ros::NodeHandle& pnh);

// ~frame_prefix, or if unset nh's namespace without its leading slashes.
std::string framePrefix(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                        const PolicyNodeParams& params);

// Names under pnh's namespace that readPolicyNodeParams does not know (YAML typos):
// uav_nav_ros::unknownParams over its names.
std::vector<std::string> unknownPolicyNodeParams(const ros::NodeHandle& pnh);

}  // namespace node
}  // namespace dual_memory_policy
