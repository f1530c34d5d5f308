// uav_sim_node: one simulated multirotor in the node's namespace (see docs/ros_interface.md).
#include "sim_ros.hpp"

#include <ros/ros.h>

#include <exception>
#include <memory>

int main(int argc, char** argv) {
  ros::init(argc, argv, "uav_sim");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::unique_ptr<uav_sim::SimRos> sim;
  try {
    sim = std::make_unique<uav_sim::SimRos>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("uav_sim_node: %s", e.what());
    return 1;
  }
  ros::spin();
  return 0;
}
