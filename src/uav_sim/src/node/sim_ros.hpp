// SimRos: the roscpp wrapper of one uav_sim::Simulator (DESIGN 3, 4.1). It owns no physics: it
// maps topics/services onto the core, stamps and publishes the core's observation, and in
// lockstep mode owns /clock. Single-threaded: every callback runs in the node's ros::spin().
#pragma once

#include "param_adapter.hpp"
#include "uav_sim/simulator.hpp"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <uav_nav_msgs/ResetEpisode.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace uav_sim {

// Logs at most once per period of wall time (rosconsole's *_THROTTLE follows ros::Time, which
// in lockstep runs many times faster than the wall clock).
class WallThrottle {
 public:
  explicit WallThrottle(double period_s) : period_s_(period_s) {}
  bool ready();

 private:
  double period_s_;
  double last_s_ = -1e300;
};

struct SimCounters {
  uint64_t steps = 0;              // control steps integrated
  uint64_t resets = 0;             // episodes started (auto, service and the first)
  uint64_t answered = 0;           // lockstep: setpoints that advanced the clock
  uint64_t duplicates = 0;         // lockstep: further answers to the scan answered last
  uint64_t stale = 0;              // lockstep: any other stamp but the latest scan's
  uint64_t holds = 0;              // transitions into timeout hover
  uint64_t republished = 0;        // lockstep: unanswered observations sent again
};

class SimRos {
 public:
  // nh: the vehicle namespace (topics); pnh: private parameters. Throws std::exception on a
  // bad parameter or a core that refuses the configuration.
  SimRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);

  const SimCounters& counters() const { return counters_; }
  void logCounters(const char* when) const;

 private:
  // One control tick: integrate a step, or start the next episode after a finished one.
  // Returns false if nothing changed (episode over and auto_reset off).
  bool advance();
  void startEpisode(int layout_id, uint64_t seed);
  void fillMessages(const ros::Time& stamp);
  void publishMessages();
  void publishStaticTransforms();
  void applySetpoint(double vx, double vy, double vz, double wz);
  void warnIfHolding();
  std::string frame(const std::string& name) const;

  void onRealtimeTick(const ros::SteadyTimerEvent& event);
  void onSetpointStamped(const geometry_msgs::TwistStamped::ConstPtr& msg);
  void onSetpointUnstamped(const geometry_msgs::Twist::ConstPtr& msg);
  bool onResetEpisode(uav_nav_msgs::ResetEpisode::Request& req,
                      uav_nav_msgs::ResetEpisode::Response& res);
  void onRepublish(const ros::WallTimerEvent& event);
  void onStatus(const ros::WallTimerEvent& event);

  ros::NodeHandle nh_;
  NodeParams params_;
  std::unique_ptr<Simulator> sim_;
  std::string odom_frame_, base_link_frame_, base_stabilized_frame_, laser_frame_;

  uint64_t next_seed_;
  size_t next_layout_index_ = 0;
  int current_layout_ = 0;

  // Lockstep clock in integer nanoseconds so each step adds exactly one control period.
  int64_t period_ns_;
  int64_t clock_ns_ = 0;
  ros::Time latest_stamp_;           // stamp of the observation last published
  ros::Time last_answered_stamp_;    // lockstep: stamp of the observation answered last
  bool answered_ = false;            // lockstep: the latest observation got its setpoint
  bool awaiting_first_answer_ = false;
  bool pending_publish_ = false;     // realtime: a service reset waits for the next tick
  bool episode_fresh_ = false;       // the episode message describes a new step or reset
  bool was_holding_ = false;

  sensor_msgs::LaserScan scan_msg_;
  nav_msgs::Odometry odom_msg_;
  uav_nav_msgs::EpisodeStep episode_msg_;
  std::vector<geometry_msgs::TransformStamped> tf_msgs_;

  ros::Publisher scan_pub_, odom_pub_, episode_pub_, clock_pub_;
  ros::Subscriber setpoint_sub_, setpoint_unstamped_sub_;
  ros::ServiceServer reset_srv_;
  ros::SteadyTimer tick_timer_;
  ros::WallTimer republish_timer_, status_timer_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;

  SimCounters counters_;
  WallThrottle reject_throttle_{2.0};
  WallThrottle hold_throttle_{2.0};
};

}  // namespace uav_sim
