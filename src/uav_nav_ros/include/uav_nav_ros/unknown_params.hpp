// Parameters under a node's private namespace that the node does not read: typos in a YAML file
// or a launch file, which roscpp would otherwise ignore without a word. uav_sim_node and
// policy_node each name their known set and warn about what this returns.
#pragma once

#include <ros/node_handle.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace uav_nav_ros {

// The names under pnh's namespace that are not in `known`, relative to that namespace (e.g.
// "reward/goal_rewrd" for /uav_sim/reward/goal_rewrd), in the parameter server's order. Names
// of nested parameters count whole ("reward/goal_reward", not "reward"); names in other
// namespaces, including siblings that share a prefix (/uav_sim_2/...), are not looked at.
// Empty if the parameter server cannot be asked.
inline std::vector<std::string> unknownParams(const ros::NodeHandle& pnh, const std::set<std::string>& known) {
  std::vector<std::string> all;
  std::vector<std::string> unknown;
  if (!pnh.getParamNames(all)) return unknown;
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& full : all) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    std::string name = full.substr(prefix.size());
    if (known.count(name) == 0) unknown.push_back(std::move(name));
  }
  return unknown;
}

}  // namespace uav_nav_ros
