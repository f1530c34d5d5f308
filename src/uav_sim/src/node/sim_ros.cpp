#include "sim_ros.hpp"

#include <rosgraph_msgs/Clock.h>

#include <cmath>
#include <stdexcept>

namespace uav_sim {
namespace {

constexpr double kRepublishPeriod_s = 0.2;
constexpr uint32_t kQueueSize = 10;

void toMsg(const Eigen::Vector3d& v, geometry_msgs::Vector3& out) {
  out.x = v.x();
  out.y = v.y();
  out.z = v.z();
}

void toMsg(const Eigen::Vector3d& v, geometry_msgs::Point& out) {
  out.x = v.x();
  out.y = v.y();
  out.z = v.z();
}

void toMsg(const Eigen::Quaterniond& q, geometry_msgs::Quaternion& out) {
  out.x = q.x();
  out.y = q.y();
  out.z = q.z();
  out.w = q.w();
}

double yawOf(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

Eigen::Quaterniond yawOnly(double yaw_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
}

geometry_msgs::TransformStamped identityTransform(const std::string& parent, const std::string& child) {
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.rotation.w = 1.0;
  return t;
}

}  // namespace

bool WallThrottle::ready() {
  const double now_s = ros::WallTime::now().toSec();
  if (now_s - last_s_ < period_s_) return false;
  last_s_ = now_s;
  return true;
}

SimRos::SimRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh),
      params_(readNodeParams(pnh)),
      sim_(std::make_unique<Simulator>(readSimConfig(pnh))),
      next_seed_(params_.seed),
      period_ns_(std::llround(1e9 / sim_->config().control_rate_hz)) {
  for (const std::string& name : unknownParams(pnh)) {
    ROS_WARN("uav_sim: unknown parameter %s/%s ignored", pnh.getNamespace().c_str(), name.c_str());
  }
  std::string prefix = params_.frame_prefix;
  if (!pnh.hasParam("frame_prefix")) {
    prefix = nh_.getNamespace();
    while (!prefix.empty() && prefix.front() == '/') prefix.erase(0, 1);
  }
  params_.frame_prefix = prefix;
  odom_frame_ = frame("odom");
  base_link_frame_ = frame("base_link");
  base_stabilized_frame_ = frame("base_stabilized");
  laser_frame_ = frame("laser");

  const LidarScan& scan = sim_->scan();
  scan_msg_.header.frame_id = laser_frame_;
  scan_msg_.angle_min = static_cast<float>(scan.angle_min_rad);
  scan_msg_.angle_increment = static_cast<float>(scan.angle_increment_rad);
  scan_msg_.angle_max = static_cast<float>(scan.angle_min_rad + scan.angle_increment_rad * (kNumBeams - 1));
  scan_msg_.time_increment = 0.0f;  // all beams are cast at the same instant
  scan_msg_.scan_time = static_cast<float>(1.0 / sim_->config().control_rate_hz);
  scan_msg_.range_min = static_cast<float>(scan.range_min_m);
  scan_msg_.range_max = static_cast<float>(scan.range_max_m);
  scan_msg_.ranges.resize(kNumBeams);
  odom_msg_.header.frame_id = odom_frame_;
  odom_msg_.child_frame_id = base_link_frame_;
  episode_msg_.header.frame_id = "map";
  tf_msgs_ = {identityTransform(odom_frame_, base_link_frame_),
              identityTransform(odom_frame_, base_stabilized_frame_)};

  scan_pub_ = nh_.advertise<sensor_msgs::LaserScan>("scan", kQueueSize);
  odom_pub_ = nh_.advertise<nav_msgs::Odometry>("mavros/local_position/odom", kQueueSize);
  episode_pub_ = nh_.advertise<uav_nav_msgs::EpisodeStep>("episode", kQueueSize);
  setpoint_sub_ = nh_.subscribe("mavros/setpoint_velocity/cmd_vel", kQueueSize,
                                &SimRos::onSetpointStamped, this, ros::TransportHints().tcpNoDelay());
  reset_srv_ = nh_.advertiseService("reset_episode", &SimRos::onResetEpisode, this);
  publishStaticTransforms();

  startEpisode(params_.layouts[next_layout_index_++ % params_.layouts.size()], next_seed_++);
  if (params_.mode == SimMode::kLockstep) {
    clock_pub_ = ros::NodeHandle().advertise<rosgraph_msgs::Clock>("/clock", kQueueSize);
    // The first observation is stamped one period after 0: ros::Time(0) means "no time yet".
    clock_ns_ = period_ns_;
    ros::Time stamp;
    stamp.fromNSec(static_cast<uint64_t>(clock_ns_));
    fillMessages(stamp);
    publishMessages();
    awaiting_first_answer_ = true;
    republish_timer_ = nh_.createWallTimer(ros::WallDuration(kRepublishPeriod_s), &SimRos::onRepublish, this);
  } else {
    setpoint_unstamped_sub_ = nh_.subscribe("mavros/setpoint_velocity/cmd_vel_unstamped", kQueueSize,
                                            &SimRos::onSetpointUnstamped, this,
                                            ros::TransportHints().tcpNoDelay());
    pending_publish_ = true;
    tick_timer_ = nh_.createSteadyTimer(ros::WallDuration(1.0 / sim_->config().control_rate_hz),
                                        &SimRos::onRealtimeTick, this);
  }
  status_timer_ = nh_.createWallTimer(ros::WallDuration(params_.status_period_s), &SimRos::onStatus, this);
  ROS_INFO("uav_sim: %s mode, %.0f Hz physics, %.0f Hz control, frames map -> %s -> {%s -> %s, %s}, "
           "layout %d, seed %llu",
           params_.mode == SimMode::kLockstep ? "lockstep" : "realtime", sim_->config().physics_rate_hz,
           sim_->config().control_rate_hz, odom_frame_.c_str(), base_link_frame_.c_str(), laser_frame_.c_str(),
           base_stabilized_frame_.c_str(), current_layout_,
           static_cast<unsigned long long>(sim_->episode().seed));
}

std::string SimRos::frame(const std::string& name) const {
  return params_.frame_prefix.empty() ? name : params_.frame_prefix + "/" + name;
}

void SimRos::startEpisode(int layout_id, uint64_t seed) {
  sim_->reset(layout_id, seed);
  current_layout_ = layout_id;
  was_holding_ = false;
  episode_fresh_ = true;
  ++counters_.resets;
}

bool SimRos::advance() {
  if (sim_->lastStep().done()) {
    if (!params_.auto_reset) return false;
    startEpisode(params_.layouts[next_layout_index_++ % params_.layouts.size()], next_seed_++);
    return true;
  }
  sim_->step();
  ++counters_.steps;
  episode_fresh_ = true;
  warnIfHolding();
  return true;
}

void SimRos::fillMessages(const ros::Time& stamp) {
  latest_stamp_ = stamp;
  const LidarScan& scan = sim_->scan();
  scan_msg_.header.stamp = stamp;
  std::copy(scan.ranges_m.begin(), scan.ranges_m.end(), scan_msg_.ranges.begin());

  const VehicleState state = sim_->state();
  odom_msg_.header.stamp = stamp;
  toMsg(state.position_m, odom_msg_.pose.pose.position);
  toMsg(state.orientation, odom_msg_.pose.pose.orientation);
  toMsg(state.linear_velocity_body_mps, odom_msg_.twist.twist.linear);
  toMsg(state.angular_velocity_body_radps, odom_msg_.twist.twist.angular);

  for (geometry_msgs::TransformStamped& t : tf_msgs_) {
    t.header.stamp = stamp;
    toMsg(state.position_m, t.transform.translation);
  }
  toMsg(state.orientation, tf_msgs_[0].transform.rotation);
  toMsg(yawOnly(yawOf(state.orientation)), tf_msgs_[1].transform.rotation);

  const StepInfo& info = sim_->lastStep();
  const EpisodeStart& episode = sim_->episode();
  episode_msg_.header.stamp = stamp;
  episode_msg_.episode_id = episode.episode_id;
  episode_msg_.step = info.step;
  episode_msg_.layout_id = episode.layout_id;
  episode_msg_.reward = info.reward.total();
  episode_msg_.reward_goal = info.reward.goal;
  episode_msg_.reward_collision = info.reward.collision;
  episode_msg_.reward_stability = info.reward.stability;
  episode_msg_.reward_smoothness = info.reward.smoothness;
  episode_msg_.reward_progress = info.reward.progress;
  episode_msg_.collided = info.collided;
  episode_msg_.crashed = info.crashed;
  episode_msg_.reached_goal = info.reached_goal;
  episode_msg_.out_of_bounds = info.out_of_bounds;
  episode_msg_.terminated = info.terminated;
  episode_msg_.truncated = info.truncated;
  toMsg(episode.goal_m, episode_msg_.goal);
}

// Order matters to consumers that react to the scan: clock first (so their ros::Time::now() has
// reached the stamp), then tf, odometry and the episode step, and the scan last.
void SimRos::publishMessages() {
  if (params_.mode == SimMode::kLockstep) {
    rosgraph_msgs::Clock clock;
    clock.clock = latest_stamp_;
    clock_pub_.publish(clock);
  }
  tf_broadcaster_.sendTransform(tf_msgs_);
  odom_pub_.publish(odom_msg_);
  if (episode_fresh_) episode_pub_.publish(episode_msg_);
  scan_pub_.publish(scan_msg_);
}

void SimRos::publishStaticTransforms() {
  // map and odom coincide in the simulator; the lidar sits at the body origin.
  static_broadcaster_.sendTransform(std::vector<geometry_msgs::TransformStamped>{
      identityTransform("map", odom_frame_), identityTransform(base_link_frame_, laser_frame_)});
}

void SimRos::applySetpoint(double vx, double vy, double vz, double wz) {
  Setpoint sp;
  sp.vx_mps = vx;
  sp.vy_mps = vy;
  sp.vz_mps = vz;
  sp.yaw_rate_radps = wz;
  if (!sim_->setSetpoint(sp) && reject_throttle_.ready()) {
    ROS_WARN("uav_sim: rejected setpoint (%g, %g, %g, %g): NaN/Inf or a component beyond %g; "
             "%llu rejected so far",
             vx, vy, vz, wz, sim_->config().controller.absurd_setpoint_limit,
             static_cast<unsigned long long>(sim_->rejectedSetpoints()));
  }
}

void SimRos::warnIfHolding() {
  const bool holding = sim_->holdingPosition();
  if (holding && !was_holding_) {
    ++counters_.holds;
    if (hold_throttle_.ready()) {
      ROS_WARN("uav_sim: no valid setpoint for %.2f s: holding position (%llu timeouts so far)",
               sim_->config().controller.setpoint_timeout_s,
               static_cast<unsigned long long>(counters_.holds));
    }
  }
  was_holding_ = holding;
}

void SimRos::onRealtimeTick(const ros::SteadyTimerEvent&) {
  if (pending_publish_) {
    pending_publish_ = false;  // a service reset: publish its step 0 without stepping
  } else if (!advance()) {
    episode_fresh_ = false;    // episode over, no auto reset: the sensors keep publishing
  }
  fillMessages(ros::Time::now());
  publishMessages();
  episode_fresh_ = false;
}

void SimRos::onSetpointStamped(const geometry_msgs::TwistStamped::ConstPtr& msg) {
  const geometry_msgs::Vector3& v = msg->twist.linear;
  if (params_.mode == SimMode::kRealtime) {
    applySetpoint(v.x, v.y, v.z, msg->twist.angular.z);
    return;
  }
  if (msg->header.stamp != latest_stamp_ || answered_) {
    // A further answer to the scan answered last is a duplicate; any other stamp (older, zero,
    // never published) is stale.
    const bool duplicate = !last_answered_stamp_.isZero() && msg->header.stamp == last_answered_stamp_;
    ++(duplicate ? counters_.duplicates : counters_.stale);
    return;
  }
  answered_ = true;
  last_answered_stamp_ = latest_stamp_;
  awaiting_first_answer_ = false;
  ++counters_.answered;
  // After a terminal step the answer only triggers the reset; its action belongs to no episode.
  if (!sim_->lastStep().done()) applySetpoint(v.x, v.y, v.z, msg->twist.angular.z);
  if (!advance()) return;  // episode over and auto_reset off: wait for reset_episode
  clock_ns_ += period_ns_;
  ros::Time stamp;
  stamp.fromNSec(static_cast<uint64_t>(clock_ns_));
  fillMessages(stamp);
  answered_ = false;
  publishMessages();
  episode_fresh_ = false;
}

void SimRos::onSetpointUnstamped(const geometry_msgs::Twist::ConstPtr& msg) {
  applySetpoint(msg->linear.x, msg->linear.y, msg->linear.z, msg->angular.z);
}

bool SimRos::onResetEpisode(uav_nav_msgs::ResetEpisode::Request& req,
                            uav_nav_msgs::ResetEpisode::Response& res) {
  const int layout = req.layout_id < 0 ? current_layout_ : req.layout_id;
  if (!isValidLayout(layout)) {
    res.success = false;
    res.message = "invalid layout id " + std::to_string(layout) + " (valid: 0.." +
                  std::to_string(kFirstDynamicLayout + kNumStaticLayouts - 1) + " and >= " +
                  std::to_string(kFirstUnseenLayout) + ")";
    ROS_WARN("uav_sim: reset_episode refused: %s", res.message.c_str());
    return true;
  }
  const uint64_t seed = req.seed == 0 ? next_seed_++ : req.seed;
  try {
    startEpisode(layout, seed);
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    ROS_WARN("uav_sim: reset_episode failed: %s", e.what());
    return true;
  }
  const EpisodeStart& episode = sim_->episode();
  res.success = true;
  res.message = "episode " + std::to_string(episode.episode_id) + ", layout " + std::to_string(layout) +
                ", seed " + std::to_string(seed);
  res.episode_id = episode.episode_id;
  res.layout_id = episode.layout_id;
  toMsg(episode.start_m, res.start.position);
  toMsg(yawOnly(episode.start_yaw_rad), res.start.orientation);
  toMsg(episode.goal_m, res.goal);

  if (params_.mode == SimMode::kLockstep) {
    // A fresh stamp, so a late answer to the previous episode's scan cannot drive this one.
    clock_ns_ += period_ns_;
    ros::Time stamp;
    stamp.fromNSec(static_cast<uint64_t>(clock_ns_));
    fillMessages(stamp);
    answered_ = false;
    awaiting_first_answer_ = true;
    publishMessages();
    episode_fresh_ = false;
  } else {
    pending_publish_ = true;
  }
  return true;
}

void SimRos::onRepublish(const ros::WallTimerEvent&) {
  if (!awaiting_first_answer_ || answered_) return;
  ++counters_.republished;
  const bool fresh = episode_fresh_;
  episode_fresh_ = true;
  publishMessages();
  episode_fresh_ = fresh;
}

void SimRos::onStatus(const ros::WallTimerEvent&) { logCounters("status"); }

void SimRos::logCounters(const char* when) const {
  ROS_INFO("uav_sim %s: %llu steps, %llu episodes, %llu answered, %llu duplicates, %llu stale, "
           "%llu republished, %llu rejected setpoints, %llu timeout holds, sim time %.2f s",
           when, static_cast<unsigned long long>(counters_.steps),
           static_cast<unsigned long long>(counters_.resets),
           static_cast<unsigned long long>(counters_.answered),
           static_cast<unsigned long long>(counters_.duplicates),
           static_cast<unsigned long long>(counters_.stale),
           static_cast<unsigned long long>(counters_.republished),
           static_cast<unsigned long long>(sim_->rejectedSetpoints()),
           static_cast<unsigned long long>(counters_.holds), sim_->time_s());
}

}  // namespace uav_sim
