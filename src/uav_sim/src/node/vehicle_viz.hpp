// VehicleViz: the rviz topics of one simulated vehicle (docs/ros_api.md 1.2), published by
// SimRos after the vehicle's sensor messages:
//   viz/scene  (visualization_msgs/MarkerArray, latched): corridor, static obstacles, mover
//              lanes and goal, once per episode (with the stamp of the episode's step 0);
//   viz/movers (visualization_msgs/MarkerArray): the movers where the physics has them;
//   viz/path   (nav_msgs/Path): the episode's flown path, one pose per control step, restarted
//              with every episode.
// Movers and path go out at most at max_rate_hz of wall-clock time (realtime at 20 Hz: every
// step; lockstep: a sample of the steps) and always on an episode's last step, and only while
// someone subscribes, so that they cost the control loop nothing when unwatched.
#pragma once

#include "uav_sim/simulator.hpp"

#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>

namespace uav_sim {

class VehicleViz {
 public:
  // nh: the vehicle's namespace; frame_id: its odom frame (markers and path are drawn in it).
  VehicleViz(ros::NodeHandle& nh, const std::string& frame_id, double max_rate_hz);

  // The simulator started a new episode: the next publish() sends its scene, the path restarts.
  void newEpisode();
  // After the vehicle's messages of `stamp` went out; `stepped`: they are a new control step
  // (false for the sensor-only ticks after an episode without auto reset).
  void publish(const Simulator& sim, const ros::Time& stamp, bool stepped);

 private:
  void publishScene(const Simulator& sim, const ros::Time& stamp);

  std::string frame_id_;
  ros::WallDuration period_;
  ros::WallTime next_publish_;
  bool scene_pending_ = true;
  bool movers_shown_ = false;  // viz/movers last showed a dynamic layout's movers
  ros::Time last_pose_stamp_;
  ros::Publisher scene_pub_, movers_pub_, path_pub_;
  visualization_msgs::MarkerArray scene_msg_, movers_msg_;
  nav_msgs::Path path_msg_;
};

}  // namespace uav_sim
