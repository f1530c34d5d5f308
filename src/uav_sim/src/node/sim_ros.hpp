// SimRos: the roscpp wrapper of uav_sim::Simulator (DESIGN 3, 4.1). It owns no physics: it maps
// topics/services onto the core, stamps and publishes the core's observation, and in lockstep
// mode owns /clock. Usually one vehicle in the node's namespace; with ~vehicles several vehicles
// (one Simulator each) share the process and, in lockstep, the clock. Single-threaded: every
// callback runs in the node's one spin loop.
#pragma once

#include "param_adapter.hpp"
#include "sim_reconfigure.hpp"
#include "uav_sim/episode_schedule.hpp"
#include "uav_sim/simulator.hpp"
#include "uav_sim/slot_counter.hpp"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <uav_nav_msgs/ResetEpisode.h>
#include <uav_nav_lcm/wall_throttle.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace uav_sim {

using uav_nav_lcm::WallThrottle;

struct SimCounters {
  uint64_t steps = 0;              // control steps integrated
  uint64_t resets = 0;             // episodes started (auto, service and the first)
  uint64_t answered = 0;           // lockstep: setpoints that answered the latest scan
  uint64_t duplicates = 0;         // lockstep: further answers to the scan answered last
  uint64_t stale = 0;              // lockstep: any other stamp but the latest scan's
  uint64_t holds = 0;              // transitions into timeout hover
  uint64_t republished = 0;        // lockstep: unanswered observations sent again
  uint64_t viz_calls = 0;          // VehicleViz::publish calls (one per published step)
  int64_t viz_total_ns = 0;        // their wall time (steady clock)
  int64_t viz_max_ns = 0;
};

class SimRos {
 public:
  // nh: the node's namespace (topics); pnh: private parameters. Throws std::exception on a bad
  // parameter or a core that refuses the configuration.
  SimRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
  ~SimRos();

  void logCounters(const char* when) const;

 private:
  struct Vehicle;

  // One control tick of a vehicle: integrate a step, or start the next episode after a finished
  // one. Returns false if nothing changed (episode over and auto_reset off).
  bool advance(Vehicle& v);
  void startEpisode(Vehicle& v, int layout_id, uint64_t seed);
  void startNextEpisode(Vehicle& v);  // the vehicle's next scheduled episode
  void fillMessages(Vehicle& v, const ros::Time& stamp);
  void publishMessages(Vehicle& v, bool with_episode);
  void publishClock();
  void applySetpoint(Vehicle& v, double vx, double vy, double vz, double wz);
  void warnIfHolding(Vehicle& v);
  // Lockstep: advances the shared clock once every vehicle that takes part has answered.
  void tryLockstepTick();
  ros::Time clockStamp() const;

  void onRealtimeTick(const ros::SteadyTimerEvent& event);
  void publishOverruns();
  void onSetpointStamped(Vehicle& v, const geometry_msgs::TwistStamped::ConstPtr& msg);
  void onSetpointUnstamped(Vehicle& v, const geometry_msgs::Twist::ConstPtr& msg);
  bool onResetEpisode(Vehicle& v, uav_nav_msgs::ResetEpisode::Request& req,
                      uav_nav_msgs::ResetEpisode::Response& res);
  void onRepublish(const ros::WallTimerEvent& event);
  void onStatus(const ros::WallTimerEvent& event);

  NodeParams params_;
  SimConfig config_;
  std::vector<std::unique_ptr<Vehicle>> vehicles_;

  // Lockstep clock in integer nanoseconds so each step adds exactly one control period.
  int64_t period_ns_;
  int64_t clock_ns_ = 0;
  ros::Time latest_stamp_;  // stamp of the observations last published
  // Realtime: control periods that missed their slot, on ~realtime_overruns (latched, on change).
  SlotCounter slots_;
  uint64_t overruns_published_ = 0;

  ros::Publisher clock_pub_, overruns_pub_;
  ros::SteadyTimer tick_timer_;
  ros::WallTimer republish_timer_, status_timer_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  std::unique_ptr<SimReconfigure> reconfigure_;  // ~world, ~lidar
};

}  // namespace uav_sim
