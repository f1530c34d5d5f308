// PolicyRos: the roscpp wrapper of one dual_memory_policy::Policy (DESIGN 3, 4.1-4.3, 6;
// docs/policy_node.md). Once per scan it builds the observation with the core's builder, steps
// the policy and publishes the MAVROS velocity setpoint stamped with the scan's stamp. The
// decisions are ROS-free (ScanSync, SensorWatch, AnswerRules, node_logic.hpp); this class holds
// the subscriptions, converts messages for them (ros_conversions.hpp), reads the parameters and
// publishes what they decide.
//
// Threads: scan, odometry, episode, ~enable, the sensor watchdog and diagnostics run on the
// global callback queue (the control thread, ros::spin() in main); ~reload_weights runs on its
// own queue and spinner thread, so loading and validating a file never delays a tick. The two
// meet only in ModelSwap (wait-free) and in atomic counters.
//
// With ~stream (explore mode, docs/training_ros.md) the node is a training producer
// (StreamProducer): the trainer's versions come through the same ModelSwap, and the control
// thread streams its experience and withholds its answer (the lockstep simulator waits) while
// the version's step quota is used up.
#pragma once

#include "answer_rules.hpp"
#include "diagnostic_fields.hpp"
#include "loaded_policy.hpp"
#include "node_logic.hpp"
#include "policy_params.hpp"
#include "scan_sync.hpp"
#include "sensor_watch.hpp"
#include "stream_producer.hpp"

#include "dual_memory_policy/policy_swap.hpp"
#include "dual_memory_policy/sampler.hpp"

#include <boost/thread/recursive_mutex.hpp>
#include <dual_memory_policy/PolicyNodeConfig.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <std_srvs/Trigger.h>
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/SetBool.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <uav_nav_msgs/ReloadWeights.h>
#include <visualization_msgs/Marker.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace dual_memory_policy {
namespace node {

// What the node counts itself; the answers' counters are AnswerRules'.
// A goal point and the frame it is given in (moved into odom by tf2 at every scan).
struct GoalPoint {
  std::string frame;
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
};

struct PolicyCounters {
  uint64_t dropped_scans = 0;  // bad geometry
  uint64_t bad_odometry = 0;   // non-finite pose or twist
  uint64_t swaps = 0;          // models adopted (~reload_weights, announces)
};

class PolicyRos {
 public:
  // nh: the vehicle namespace (topics); pnh: private parameters. Throws std::exception (a
  // WeightFileError or std::invalid_argument naming the parameter) if the node cannot start.
  PolicyRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
  ~PolicyRos();
  PolicyRos(const PolicyRos&) = delete;
  PolicyRos& operator=(const PolicyRos&) = delete;

 private:
  // ---- control thread ----
  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg);
  void onOdometry(const nav_msgs::Odometry::ConstPtr& msg);
  void onEpisode(const uav_nav_msgs::EpisodeStep::ConstPtr& msg);
  bool onEnable(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);
  // `goal` (a real vehicle): replaces ~goal and the previous goal message; the memory restarts.
  void onGoal(const geometry_msgs::PoseStamped::ConstPtr& msg);
  bool onResetMemory(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  // dynamic_reconfigure (enabled, action_scale): a refused request is answered with the current
  // configuration and a warning, and nothing changes.
  void onReconfigure(PolicyNodeConfig& config, uint32_t level);
  // ~enable and reconfigure: returns the log line.
  std::string setEnabled(bool enabled);
  PolicyNodeConfig currentConfig() const;
  void onWatchdog(const ros::SteadyTimerEvent& event);
  void onDiagnostics(const ros::SteadyTimerEvent& event);

  void answerPending();  // if ScanSync says its partners are in
  void answerScan(sensor_msgs::LaserScan::ConstPtr scan, bool unsynced);
  void stepPolicy(const sensor_msgs::LaserScan& scan, const std::optional<EpisodeInfo>& episode,
                  bool terminal, const Eigen::Vector3d& goal_odom);
  // goal: from the episode message, else the `goal` topic, else ~goal; false (warned) if none
  // or no transform into odom.
  bool goalInOdom(const std::optional<GoalPoint>& goal, Eigen::Vector3d* goal_odom);
  void adoptPendingModel();
  void resetMemory();
  // Answers the scan with this stamp: published if enabled, kept for duplicates and ~enable;
  // disabled with ~zero_when_disabled a zero setpoint goes out instead.
  void answer(const ros::Time& stamp, const Action& setpoint, bool zero);
  void publishZero(const ros::Time& stamp);
  // ~stream: a new version or a larger quota may let the withheld observation be answered.
  void onStreamWake();
  // Every /diagnostics value; its counters are also the shutdown summary.
  DiagnosticFields diagnosticFields(const LatencySummary& lat) const;

  // ---- ~reload_weights thread ----
  bool onReloadWeights(uav_nav_msgs::ReloadWeights::Request& req,
                       uav_nav_msgs::ReloadWeights::Response& res);
  void onCollectRetired(const ros::SteadyTimerEvent& event);

  // ---- construction ----
  // ~weights, or with ~stream and no ~weights the file of the trainer's first announce.
  std::unique_ptr<LoadedPolicy> initialModel();
  void connect();

  ros::NodeHandle nh_, pnh_;
  PolicyNodeParams params_;
  std::string odom_frame_, base_stabilized_frame_;
  std::unique_ptr<StreamProducer> producer_;  // ~stream only; before swap_ (initialModel)
  ModelSwap<LoadedPolicy> swap_;
  GaussianSampler sampler_;

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;

  // control-thread state
  ScanSync sync_;
  SensorWatch sensors_;
  AnswerRules rules_;
  sensor_msgs::LaserScan::ConstPtr pending_scan_;  // ScanSync's pending stamp
  std::chrono::steady_clock::time_point pending_received_;
  std::optional<VehicleView> vehicle_;  // of the latest valid odometry
  std::optional<GoalPoint> goal_;       // ~goal, then the latest valid `goal` message
  geometry_msgs::TwistStamped answer_msg_, watchdog_msg_;
  StepRecord record_;
  bool record_latency_ = true;  // not for withheld answers: they waited for the trainer
  double action_scale_;         // ~action_scale, reconfigurable
  LatencyWindow latency_;
  PolicyCounters counters_;
  WallThrottle silence_throttle_{2.0}, scan_throttle_{2.0}, odom_throttle_{2.0},
      nonfinite_throttle_{2.0}, goal_throttle_{2.0}, goal_msg_throttle_{2.0}, sync_throttle_{5.0}, gap_throttle_{5.0};

  // shared with the reload thread
  std::atomic<uint64_t> reloads_ok_{0}, reloads_failed_{0};
  std::atomic<uint64_t> active_version_{0};  // policy_version of the model flying

  ros::Publisher setpoint_pub_, diagnostics_pub_;
  ros::Publisher viz_pub_;  // ~viz: the published setpoint as an arrow, only while watched
  visualization_msgs::Marker viz_msg_;
  ros::Subscriber scan_sub_, odom_sub_, episode_sub_, goal_sub_;
  ros::ServiceServer enable_srv_, reset_memory_srv_, reload_srv_;
  ros::SteadyTimer watchdog_timer_, diagnostics_timer_, collect_timer_;

  // On the global queue (the control thread); created last, as its first callback uses the rest.
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PolicyNodeConfig>> reconfigure_;

  ros::CallbackQueue reload_queue_;
  ros::AsyncSpinner reload_spinner_;

  // ~stream, control thread
  ExperienceStream* stream_ = nullptr;  // producer_'s
  sensor_msgs::LaserScan::ConstPtr withheld_scan_;  // AnswerRules::withholding()
};

}  // namespace node
}  // namespace dual_memory_policy
