// policy_node: flies one vehicle with a dual_memory_policy weight file (docs/policy_node.md).
#include "policy_ros.hpp"

#include <ros/ros.h>

#include <exception>
#include <memory>

int main(int argc, char** argv) {
  ros::init(argc, argv, "policy");
  // These outlive a failed construction: dropping the last NodeHandle shuts ROS (and its
  // logging) down before the fatal message could be printed.
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::unique_ptr<dual_memory_policy::node::PolicyRos> node;
  try {
    node = std::make_unique<dual_memory_policy::node::PolicyRos>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("policy_node: cannot start: %s", e.what());
    return 1;
  }
  ros::spin();
  return 0;
}
