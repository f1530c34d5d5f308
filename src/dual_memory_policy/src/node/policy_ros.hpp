// PolicyRos: the roscpp wrapper of one dual_memory_policy::Policy (DESIGN 3, 4.1-4.3, 6;
// docs/policy_node.md). Once per scan it builds the observation with the core's builder, steps
// the policy and publishes the MAVROS velocity setpoint stamped with the scan's stamp.
//
// Threads: scan, odometry, episode, ~enable, the sensor watchdog and diagnostics run on the
// global callback queue (the control thread, ros::spin() in main); ~reload_weights runs on its
// own queue and spinner thread, so loading and validating a file never delays a tick. The two
// meet only in ModelSwap (wait-free) and in atomic counters.
//
// With ~stream (explore mode, docs/training_ros.md) the node is a training producer: an
// AnnounceFollower thread receives the trainer's announces, the reload thread loads and verifies
// each new version and offers it through the same ModelSwap, and both post a wake-up onto the
// control thread's queue; the control thread joins, chunks and publishes the experience and
// withholds its answer (the lockstep simulator waits) while the version's step quota is used up.
#pragma once

#include "experience_streamer.hpp"
#include "node_logic.hpp"
#include "policy_params.hpp"

#include "dual_memory_policy/policy_swap.hpp"
#include "dual_memory_policy/sampler.hpp"
#include "uav_nav_lcm/announce_follower.hpp"

#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/SetBool.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <uav_nav_msgs/ReloadWeights.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace dual_memory_policy {
namespace node {

// A validated model together with where it came from; ModelSwap moves it as one piece.
struct LoadedPolicy {
  LoadedPolicy(const WeightFile& weights, std::string path)
      : policy(weights), path(std::move(path)), sha256_hex(weights.sha256Hex()) {}
  void reset() noexcept { policy.reset(); }
  bool continueFrom(const LoadedPolicy& prev) noexcept { return policy.continueFrom(prev.policy); }

  Policy policy;
  std::string path;
  std::string sha256_hex;
  std::optional<AnnouncedVersion> announced;  // loaded for a trainer's announce (~stream)
};

struct PolicyCounters {
  uint64_t steps = 0;              // policy steps taken
  uint64_t published = 0;          // policy setpoints published
  uint64_t zero_setpoints = 0;     // safety zeros published (silence, non-finite, no goal)
  uint64_t dropped_scans = 0;      // bad geometry
  uint64_t bad_odometry = 0;       // non-finite pose or twist
  uint64_t unsynced_scans = 0;     // answered without their own odometry / episode message
  uint64_t duplicate_scans = 0;    // a stamp already answered: the last setpoint sent again
  uint64_t nonfinite_outputs = 0;  // network output or sample not finite
  uint64_t sensor_timeouts = 0;    // transitions into sensor silence
  uint64_t memory_resets = 0;
  uint64_t swaps = 0;              // models adopted (~reload_weights, announces)
  uint64_t withheld_scans = 0;     // ~stream: observations left unanswered at the step quota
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
  struct OdomSample {
    ros::Time stamp;
    VehicleView vehicle;
  };

  // ---- control thread ----
  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg);
  void onOdometry(const nav_msgs::Odometry::ConstPtr& msg);
  void onEpisode(const uav_nav_msgs::EpisodeStep::ConstPtr& msg);
  bool onEnable(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);
  void onWatchdog(const ros::SteadyTimerEvent& event);
  void onDiagnostics(const ros::SteadyTimerEvent& event);

  // Answers the pending scan once its odometry and episode message (same stamp) are in, or
  // right away where the sources do not stamp alike (a real vehicle).
  void tryAnswerPending();
  void answerScan(sensor_msgs::LaserScan::ConstPtr scan, bool unsynced);
  bool sensorsSilent(const ros::Time& now, std::string* why) const;
  std::optional<EpisodeInfo> episodeFor(const ros::Time& stamp, Eigen::Vector3d* goal_map) const;
  const uav_nav_msgs::EpisodeStep* exactEpisode(const ros::Time& stamp) const;
  bool goalInOdom(const Eigen::Vector3d& goal_map, Eigen::Vector3d* goal_odom);
  void adoptPendingModel();
  void resetMemory();
  // Answers the scan with this stamp: published if enabled, kept for duplicates and ~enable.
  void answer(const ros::Time& stamp, const Action& setpoint, bool zero);
  void publishWatchdogZero(const ros::Time& stamp);
  void fillSetpoint(geometry_msgs::TwistStamped& msg, const ros::Time& stamp,
                    const Action& setpoint) const;
  void recordLatency();
  // ~stream: the outcome of the step waiting for this stamp's observation goes to the stream.
  void joinOutcome(const ros::Time& stamp);
  // ~stream: a new version or a larger quota may let the withheld observation be answered.
  void onStreamWake();
  void postToControl(std::function<void()> f);

  // ---- ~reload_weights thread ----
  bool onReloadWeights(uav_nav_msgs::ReloadWeights::Request& req,
                       uav_nav_msgs::ReloadWeights::Response& res);
  void onCollectRetired(const ros::SteadyTimerEvent& event);
  std::unique_ptr<LoadedPolicy> loadAnnounced(const uav_nav_lcm::AnnounceInfo& info);
  void onAnnouncedLoad(const uav_nav_lcm::AnnounceInfo& info);

  // ---- construction ----
  std::unique_ptr<uav_nav_lcm::AnnounceFollower> makeFollower() const;
  // ~weights, or with ~stream and no ~weights the file of the trainer's first announce.
  std::unique_ptr<LoadedPolicy> initialModel();

  // ---- AnnounceFollower thread ----
  void onAnnounceReceived(const uav_nav_lcm::AnnounceInfo& info);

  ros::NodeHandle nh_, pnh_;
  PolicyNodeParams params_;
  std::string odom_frame_, base_stabilized_frame_;
  uav_nav_lcm::Key lcm_key_;                    // ~stream only
  std::unique_ptr<uav_nav_lcm::AnnounceFollower> follower_;  // ~stream only; before swap_ (initialModel)
  int stream_lstm_dim_ = -1;  // fixed by the first announced model; constructor, then reload thread
  ModelSwap<LoadedPolicy> swap_;
  GaussianSampler sampler_;
  EpisodeMemoryRule memory_rule_;

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;

  // control-thread state
  bool enabled_;
  sensor_msgs::LaserScan::ConstPtr pending_scan_;
  std::chrono::steady_clock::time_point pending_received_;
  std::optional<OdomSample> odom_;
  bool stamps_alike_ = false;  // odometry carries the scans' stamps (the simulator)
  bool episodes_seen_ = false;
  std::array<uav_nav_msgs::EpisodeStep::ConstPtr, 8> episodes_;  // ring, newest at episode_next_-1
  size_t episode_next_ = 0;
  ros::Time last_scan_rx_, last_odom_rx_;  // ROS time of receipt
  bool silent_ = false;
  ros::Time last_answered_stamp_;
  geometry_msgs::TwistStamped answer_msg_, watchdog_msg_;
  bool have_answer_ = false;
  bool answer_published_ = false;
  StepRecord record_;
  bool record_latency_ = true;  // not for withheld answers: they waited for the trainer
  LatencyWindow latency_;
  PolicyCounters counters_;
  uint64_t nonfinite_at_last_diagnostics_ = 0;
  WallThrottle silence_throttle_{2.0}, scan_throttle_{2.0}, odom_throttle_{2.0},
      nonfinite_throttle_{2.0}, goal_throttle_{2.0}, sync_throttle_{5.0}, gap_throttle_{5.0};

  // shared with the reload thread
  std::atomic<uint64_t> reloads_ok_{0}, reloads_failed_{0};
  std::atomic<uint64_t> active_version_{0};  // policy_version of the model flying

  ros::Publisher setpoint_pub_, diagnostics_pub_;
  ros::Subscriber scan_sub_, odom_sub_, episode_sub_;
  ros::ServiceServer enable_srv_, reload_srv_;
  ros::SteadyTimer watchdog_timer_, diagnostics_timer_, collect_timer_;

  ros::CallbackQueue reload_queue_;
  ros::AsyncSpinner reload_spinner_;

  // ~stream, control thread
  std::unique_ptr<lcm::LCM> stream_lcm_;  // publishing only (the follower has its own)
  std::unique_ptr<uav_nav_lcm::LcmChunkPublisher> chunk_pub_;
  std::unique_ptr<uav_nav_lcm::SealedPublisher> status_pub_;
  std::unique_ptr<ExperienceStream> stream_;
  sensor_msgs::LaserScan::ConstPtr withheld_scan_;
  ros::Time last_joined_stamp_;
  // ~stream, follower and reload threads: the (session, version) being loaded or loaded
  std::mutex request_mutex_;
  std::optional<std::pair<int64_t, int32_t>> requested_;
  std::atomic<uint64_t> announced_loads_ok_{0}, announced_loads_refused_{0};
};

}  // namespace node
}  // namespace dual_memory_policy
