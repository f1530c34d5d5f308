#include "sim_ros.hpp"

#include "vehicle_viz.hpp"

#include <rosgraph_msgs/Clock.h>
#include <std_msgs/UInt64.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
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

// ", viz 12.3 us/step mean, 45.6 us max": the rviz topics' cost per published step ("" without).
std::string vizCost(const SimCounters& c) {
  if (c.viz_calls == 0) return "";
  char buf[96];
  std::snprintf(buf, sizeof buf, ", viz %.1f us/step mean, %.1f us max", 1e-3 * static_cast<double>(c.viz_total_ns) / static_cast<double>(c.viz_calls),
                1e-3 * static_cast<double>(c.viz_max_ns));
  return buf;
}

std::string withoutLeadingSlash(std::string name) {
  while (!name.empty() && name.front() == '/') name.erase(0, 1);
  return name;
}

}  // namespace

// One simulated vehicle: its core, topics, service, reusable messages and lockstep state.
struct SimRos::Vehicle {
  std::string name;  // namespace without the leading slash, for log lines
  ros::NodeHandle nh;
  std::unique_ptr<Simulator> sim;
  std::string odom_frame, base_link_frame, base_stabilized_frame, laser_frame;

  // Vehicle i of N follows EpisodeSchedule(layouts, seed, i, N), reset_episode included.
  std::optional<EpisodeSchedule> schedule;
  int current_layout = 0;

  ros::Time last_answered_stamp;       // lockstep: stamp of the observation answered last
  bool answered = false;               // lockstep: the latest observation got its setpoint
  bool awaiting_first_answer = false;  // lockstep: re-publish until answered
  bool pending_publish = false;        // a service reset waits for the next tick to publish step 0
  bool was_holding = false;

  sensor_msgs::LaserScan scan_msg;
  nav_msgs::Odometry odom_msg;
  uav_nav_msgs::EpisodeStep episode_msg;
  std::vector<geometry_msgs::TransformStamped> tf_msgs;

  ros::Publisher scan_pub, odom_pub, episode_pub;
  std::unique_ptr<VehicleViz> viz;  // ~viz/enabled
  std::unique_ptr<RayLidar> other_lidar;  // ~scan/beams: `scan` is this lidar's
  ros::Subscriber setpoint_sub, setpoint_unstamped_sub;
  ros::ServiceServer reset_srv;

  SimCounters counters;
  WallThrottle reject_throttle{2.0};
  WallThrottle hold_throttle{2.0};

  std::string frame(const std::string& prefix, const std::string& leaf) const {
    return prefix.empty() ? leaf : prefix + "/" + leaf;
  }
  // Lockstep: a done vehicle without auto reset waits for reset_episode and holds nobody up.
  bool idle(bool auto_reset) const { return !pending_publish && !auto_reset && sim->lastStep().done(); }
  bool ready() const { return answered || pending_publish; }
};

SimRos::SimRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : params_(readNodeParams(pnh)),
      config_(readSimConfig(pnh)),
      period_ns_(std::llround(1e9 / config_.control_rate_hz)),
      slots_(period_ns_) {
  for (const std::string& name : unknownParams(pnh)) {
    ROS_WARN("uav_sim: unknown parameter %s/%s ignored", pnh.getNamespace().c_str(), name.c_str());
  }
  const bool lockstep = params_.mode == SimMode::kLockstep;
  const bool fleet = !params_.vehicles.empty();
  const std::vector<std::string> names = fleet ? params_.vehicles : std::vector<std::string>{""};
  std::vector<geometry_msgs::TransformStamped> statics;

  for (size_t i = 0; i < names.size(); ++i) {
    auto v = std::make_unique<Vehicle>();
    Vehicle& r = *v;
    r.nh = fleet ? ros::NodeHandle(nh, names[i]) : nh;
    r.name = withoutLeadingSlash(r.nh.getNamespace());
    const std::string prefix =
        (!fleet && pnh.hasParam("frame_prefix")) ? params_.frame_prefix : r.name;
    r.odom_frame = r.frame(prefix, "odom");
    r.base_link_frame = r.frame(prefix, "base_link");
    r.base_stabilized_frame = r.frame(prefix, "base_stabilized");
    r.laser_frame = r.frame(prefix, "laser");
    r.sim = std::make_unique<Simulator>(config_);
    r.schedule.emplace(params_.layouts, params_.seed, i, names.size());

    const LidarScan& scan = r.sim->scan();
    r.scan_msg.header.frame_id = r.laser_frame;
    r.scan_msg.angle_min = static_cast<float>(scan.angle_min_rad);
    r.scan_msg.angle_increment = static_cast<float>(scan.angle_increment_rad);
    r.scan_msg.angle_max = static_cast<float>(scan.angle_min_rad + scan.angle_increment_rad * (kNumBeams - 1));
    if (params_.scan_beams > 0) {
      const BeamLayout layout = centredLayout(params_.scan_beams, params_.scan_fov_deg * M_PI / 180.0);
      r.other_lidar = std::make_unique<RayLidar>(layout, config_.lidar.range_max_m);
      r.scan_msg.angle_min = static_cast<float>(layout.angle_min_rad);
      r.scan_msg.angle_increment = static_cast<float>(layout.angle_increment_rad);
      r.scan_msg.angle_max = static_cast<float>(layout.angle_min_rad + layout.angle_increment_rad * (layout.beams - 1));
    }
    r.scan_msg.time_increment = 0.0f;  // all beams are cast at the same instant
    r.scan_msg.scan_time = static_cast<float>(1.0 / config_.control_rate_hz);
    r.scan_msg.range_min = static_cast<float>(scan.range_min_m);
    r.scan_msg.range_max = static_cast<float>(scan.range_max_m);
    r.scan_msg.ranges.resize(r.other_lidar ? static_cast<size_t>(r.other_lidar->layout().beams) : kNumBeams);
    r.odom_msg.header.frame_id = r.odom_frame;
    r.odom_msg.child_frame_id = r.base_link_frame;
    r.episode_msg.header.frame_id = "map";
    r.tf_msgs = {identityTransform(r.odom_frame, r.base_link_frame),
                 identityTransform(r.odom_frame, r.base_stabilized_frame)};
    // map and odom coincide in the simulator; the lidar sits at the body origin.
    statics.push_back(identityTransform("map", r.odom_frame));
    statics.push_back(identityTransform(r.base_link_frame, r.laser_frame));

    Vehicle* vp = v.get();
    r.scan_pub = r.nh.advertise<sensor_msgs::LaserScan>("scan", kQueueSize);
    r.odom_pub = r.nh.advertise<nav_msgs::Odometry>("mavros/local_position/odom", kQueueSize);
    if (params_.publish_episode) r.episode_pub = r.nh.advertise<uav_nav_msgs::EpisodeStep>("episode", kQueueSize);
    r.setpoint_sub = r.nh.subscribe<geometry_msgs::TwistStamped>(
        "mavros/setpoint_velocity/cmd_vel", kQueueSize,
        [this, vp](const geometry_msgs::TwistStamped::ConstPtr& msg) { onSetpointStamped(*vp, msg); },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    if (!lockstep) {
      r.setpoint_unstamped_sub = r.nh.subscribe<geometry_msgs::Twist>(
          "mavros/setpoint_velocity/cmd_vel_unstamped", kQueueSize,
          [this, vp](const geometry_msgs::Twist::ConstPtr& msg) { onSetpointUnstamped(*vp, msg); },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    }
    r.reset_srv = r.nh.advertiseService<uav_nav_msgs::ResetEpisode::Request, uav_nav_msgs::ResetEpisode::Response>(
        "reset_episode", [this, vp](uav_nav_msgs::ResetEpisode::Request& req,
                                    uav_nav_msgs::ResetEpisode::Response& res) {
          return onResetEpisode(*vp, req, res);
        });
    if (params_.viz) r.viz = std::make_unique<VehicleViz>(r.nh, r.odom_frame, params_.viz_max_rate_hz);
    startNextEpisode(r);
    vehicles_.push_back(std::move(v));
  }
  static_broadcaster_.sendTransform(statics);

  if (lockstep) {
    clock_pub_ = ros::NodeHandle().advertise<rosgraph_msgs::Clock>("/clock", kQueueSize);
    // The first observation is stamped one period after 0: ros::Time(0) means "no time yet".
    clock_ns_ = period_ns_;
    latest_stamp_ = clockStamp();
    publishClock();
    for (auto& v : vehicles_) {
      fillMessages(*v, latest_stamp_);
      publishMessages(*v, true);
      v->awaiting_first_answer = true;
    }
    republish_timer_ = nh.createWallTimer(ros::WallDuration(kRepublishPeriod_s), &SimRos::onRepublish, this);
  } else {
    for (auto& v : vehicles_) v->pending_publish = true;
    overruns_pub_ = ros::NodeHandle(pnh).advertise<std_msgs::UInt64>("realtime_overruns", 1, true);
    publishOverruns();
    tick_timer_ = nh.createSteadyTimer(ros::WallDuration(1.0 / config_.control_rate_hz),
                                       &SimRos::onRealtimeTick, this);
  }
  status_timer_ = nh.createWallTimer(ros::WallDuration(params_.status_period_s), &SimRos::onStatus, this);
  reconfigure_ = std::make_unique<SimReconfigure>(pnh, episodeWorldParams(config_), [this](const EpisodeWorldParams& p) {
    validateEpisodeWorldParams(p);  // every vehicle takes it, or none
    for (auto& v : vehicles_) v->sim->setEpisodeWorldParams(p);
  });
  for (const auto& v : vehicles_) {
    ROS_INFO("uav_sim: %s mode, %.0f Hz physics, %.0f Hz control, topics %s/..., frames map -> %s -> "
             "{%s -> %s, %s}, layout %d, seed %llu, scan %zu beams over %.1f deg%s",
             lockstep ? "lockstep" : "realtime", config_.physics_rate_hz, config_.control_rate_hz,
             v->nh.getNamespace().c_str(), v->odom_frame.c_str(), v->base_link_frame.c_str(),
             v->laser_frame.c_str(), v->base_stabilized_frame.c_str(), v->current_layout,
             static_cast<unsigned long long>(v->sim->episode().seed), v->scan_msg.ranges.size(),
             v->other_lidar ? params_.scan_fov_deg : 360.0, params_.publish_episode ? "" : ", no episode topic");
  }
}

SimRos::~SimRos() = default;

ros::Time SimRos::clockStamp() const {
  ros::Time stamp;
  stamp.fromNSec(static_cast<uint64_t>(clock_ns_));
  return stamp;
}

void SimRos::startNextEpisode(Vehicle& v) {
  const EpisodeSpec e = v.schedule->next();
  startEpisode(v, e.layout_id, e.seed);
}

void SimRos::startEpisode(Vehicle& v, int layout_id, uint64_t seed) {
  v.sim->reset(layout_id, seed);
  v.current_layout = layout_id;
  v.was_holding = false;
  ++v.counters.resets;
  if (v.viz) v.viz->newEpisode();
}

bool SimRos::advance(Vehicle& v) {
  if (v.sim->lastStep().done()) {
    if (!params_.auto_reset) return false;
    startNextEpisode(v);
    return true;
  }
  v.sim->step();
  ++v.counters.steps;
  warnIfHolding(v);
  return true;
}

void SimRos::fillMessages(Vehicle& v, const ros::Time& stamp) {
  const LidarScan& scan = v.sim->scan();
  v.scan_msg.header.stamp = stamp;
  if (v.other_lidar) {
    v.sim->castScan(*v.other_lidar, v.scan_msg.ranges);
  } else {
    std::copy(scan.ranges_m.begin(), scan.ranges_m.end(), v.scan_msg.ranges.begin());
  }

  const VehicleState state = v.sim->state();
  v.odom_msg.header.stamp = stamp;
  toMsg(state.position_m, v.odom_msg.pose.pose.position);
  toMsg(state.orientation, v.odom_msg.pose.pose.orientation);
  toMsg(state.linear_velocity_body_mps, v.odom_msg.twist.twist.linear);
  toMsg(state.angular_velocity_body_radps, v.odom_msg.twist.twist.angular);

  for (geometry_msgs::TransformStamped& t : v.tf_msgs) {
    t.header.stamp = stamp;
    toMsg(state.position_m, t.transform.translation);
  }
  toMsg(state.orientation, v.tf_msgs[0].transform.rotation);
  toMsg(yawOnly(yawOf(state.orientation)), v.tf_msgs[1].transform.rotation);

  const StepInfo& info = v.sim->lastStep();
  const EpisodeStart& episode = v.sim->episode();
  uav_nav_msgs::EpisodeStep& e = v.episode_msg;
  e.header.stamp = stamp;
  e.episode_id = episode.episode_id;
  e.step = info.step;
  e.layout_id = episode.layout_id;
  e.reward = info.reward.total();
  e.reward_goal = info.reward.goal;
  e.reward_collision = info.reward.collision;
  e.reward_stability = info.reward.stability;
  e.reward_smoothness = info.reward.smoothness;
  e.reward_progress = info.reward.progress;
  e.collided = info.collided;
  e.crashed = info.crashed;
  e.reached_goal = info.reached_goal;
  e.out_of_bounds = info.out_of_bounds;
  e.terminated = info.terminated;
  e.truncated = info.truncated;
  e.outcome = static_cast<uint8_t>(info.outcome);
  toMsg(episode.goal_m, e.goal);
}

// Order matters to consumers that react to the scan: tf, odometry and the episode step first,
// the scan last (and /clock, in lockstep, before all of them: see publishClock's callers); the
// rviz topics after the scan, off the answerer's path.
void SimRos::publishMessages(Vehicle& v, bool with_episode) {
  tf_broadcaster_.sendTransform(v.tf_msgs);
  v.odom_pub.publish(v.odom_msg);
  if (with_episode && params_.publish_episode) v.episode_pub.publish(v.episode_msg);
  v.scan_pub.publish(v.scan_msg);
  if (!v.viz) return;
  const auto start = std::chrono::steady_clock::now();
  v.viz->publish(*v.sim, v.scan_msg.header.stamp, with_episode);
  const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count();
  ++v.counters.viz_calls;
  v.counters.viz_total_ns += ns;
  v.counters.viz_max_ns = std::max(v.counters.viz_max_ns, ns);
}

void SimRos::publishClock() {
  rosgraph_msgs::Clock clock;
  clock.clock = latest_stamp_;
  clock_pub_.publish(clock);
}

void SimRos::applySetpoint(Vehicle& v, double vx, double vy, double vz, double wz) {
  Setpoint sp;
  sp.vx_mps = vx;
  sp.vy_mps = vy;
  sp.vz_mps = vz;
  sp.yaw_rate_radps = wz;
  if (!v.sim->setSetpoint(sp) && v.reject_throttle.ready()) {
    ROS_WARN("uav_sim %s: rejected setpoint (%g, %g, %g, %g): NaN/Inf or a component beyond %g; "
             "%llu rejected so far",
             v.name.c_str(), vx, vy, vz, wz, config_.controller.absurd_setpoint_limit,
             static_cast<unsigned long long>(v.sim->rejectedSetpoints()));
  }
}

void SimRos::warnIfHolding(Vehicle& v) {
  const bool holding = v.sim->holdingPosition();
  if (holding && !v.was_holding) {
    ++v.counters.holds;
    if (v.hold_throttle.ready()) {
      ROS_WARN("uav_sim %s: no valid setpoint for %.2f s: holding position (%llu timeouts so far)",
               v.name.c_str(), config_.controller.setpoint_timeout_s,
               static_cast<unsigned long long>(v.counters.holds));
    }
  }
  v.was_holding = holding;
}

void SimRos::onRealtimeTick(const ros::SteadyTimerEvent& event) {
  latest_stamp_ = ros::Time::now();
  for (auto& vp : vehicles_) {
    Vehicle& v = *vp;
    bool fresh = true;
    if (v.pending_publish) {
      v.pending_publish = false;  // a service reset: publish its step 0 without stepping
    } else {
      fresh = advance(v);         // false: episode over, no auto reset; the sensors keep publishing
    }
    fillMessages(v, latest_stamp_);
    publishMessages(v, fresh);
  }
  // The slot ends when every vehicle's observation is out; what the policies do after is theirs.
  slots_.tick(static_cast<int64_t>(event.current_expected.toNSec()),
              static_cast<int64_t>(ros::SteadyTime::now().toNSec()));
  if (slots_.overruns() != overruns_published_) publishOverruns();
}

void SimRos::publishOverruns() {
  std_msgs::UInt64 msg;
  msg.data = slots_.overruns();
  overruns_pub_.publish(msg);
  overruns_published_ = msg.data;
}

void SimRos::onSetpointStamped(Vehicle& v, const geometry_msgs::TwistStamped::ConstPtr& msg) {
  const geometry_msgs::Vector3& lin = msg->twist.linear;
  if (params_.mode == SimMode::kRealtime) {
    applySetpoint(v, lin.x, lin.y, lin.z, msg->twist.angular.z);
    return;
  }
  if (msg->header.stamp != latest_stamp_ || v.answered || v.pending_publish) {
    // A further answer to the scan answered last is a duplicate; any other stamp (older, zero,
    // never published, or the old episode's after a service reset) is stale.
    const bool duplicate = !v.last_answered_stamp.isZero() && msg->header.stamp == v.last_answered_stamp;
    ++(duplicate ? v.counters.duplicates : v.counters.stale);
    return;
  }
  v.answered = true;
  v.awaiting_first_answer = false;
  v.last_answered_stamp = latest_stamp_;
  ++v.counters.answered;
  // After a terminal step the answer only triggers the reset; its action belongs to no episode.
  if (!v.sim->lastStep().done()) applySetpoint(v, lin.x, lin.y, lin.z, msg->twist.angular.z);
  tryLockstepTick();
}

void SimRos::tryLockstepTick() {
  bool any_active = false;
  for (const auto& v : vehicles_) {
    if (v->idle(params_.auto_reset)) continue;
    if (!v->ready()) return;
    any_active = true;
  }
  if (!any_active) return;  // every episode over and auto_reset off: wait for reset_episode
  clock_ns_ += period_ns_;
  latest_stamp_ = clockStamp();
  publishClock();
  for (auto& vp : vehicles_) {
    Vehicle& v = *vp;
    if (v.idle(params_.auto_reset)) continue;
    if (v.pending_publish) {
      v.pending_publish = false;
    } else {
      advance(v);
    }
    fillMessages(v, latest_stamp_);
    v.answered = false;
    publishMessages(v, true);
  }
}

void SimRos::onSetpointUnstamped(Vehicle& v, const geometry_msgs::Twist::ConstPtr& msg) {
  applySetpoint(v, msg->linear.x, msg->linear.y, msg->linear.z, msg->angular.z);
}

bool SimRos::onResetEpisode(Vehicle& v, uav_nav_msgs::ResetEpisode::Request& req,
                            uav_nav_msgs::ResetEpisode::Response& res) {
  const int layout = req.layout_id < 0 ? v.current_layout : req.layout_id;
  if (!isValidLayout(layout)) {
    res.success = false;
    res.message = "invalid layout id " + std::to_string(layout) + " (valid: 0.." +
                  std::to_string(kFirstDynamicLayout + kNumStaticLayouts - 1) + " and >= " +
                  std::to_string(kFirstUnseenLayout) + ")";
    ROS_WARN("uav_sim %s: reset_episode refused: %s", v.name.c_str(), res.message.c_str());
    return true;
  }
  // Every reset takes the vehicle's next scheduled episode, so the automatic episodes after it
  // go on with the schedule; the request's seed (if not 0) replaces the scheduled seed, and its
  // layout_id replaces the layout (< 0: the current layout, as the service documents).
  const EpisodeSpec slot = v.schedule->next();
  const uint64_t seed = req.seed == 0 ? slot.seed : req.seed;
  try {
    startEpisode(v, layout, seed);
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    ROS_WARN("uav_sim %s: reset_episode failed: %s", v.name.c_str(), e.what());
    return true;
  }
  const EpisodeStart& episode = v.sim->episode();
  res.success = true;
  res.message = "episode " + std::to_string(episode.episode_id) + ", layout " + std::to_string(layout) +
                ", seed " + std::to_string(seed);
  res.episode_id = episode.episode_id;
  res.layout_id = episode.layout_id;
  toMsg(episode.start_m, res.start.position);
  toMsg(yawOnly(episode.start_yaw_rad), res.start.orientation);
  toMsg(episode.goal_m, res.goal);

  // Step 0 goes out with the next tick; in lockstep that tick comes at once unless other
  // vehicles still owe an answer, and its fresh stamp keeps a late answer to the previous
  // episode's scan from driving this one.
  v.pending_publish = true;
  if (params_.mode == SimMode::kLockstep) {
    v.answered = false;
    v.awaiting_first_answer = true;
    tryLockstepTick();
  }
  return true;
}

void SimRos::onRepublish(const ros::WallTimerEvent&) {
  bool clock_sent = false;
  for (auto& v : vehicles_) {
    if (!v->awaiting_first_answer || v->answered || v->pending_publish) continue;
    if (!clock_sent) {
      publishClock();
      clock_sent = true;
    }
    ++v->counters.republished;
    publishMessages(*v, true);
  }
}

void SimRos::onStatus(const ros::WallTimerEvent&) { logCounters("status"); }

void SimRos::logCounters(const char* when) const {
  for (const auto& v : vehicles_) {
    const SimCounters& c = v->counters;
    ROS_INFO("uav_sim %s %s: %llu steps, %llu episodes, %llu answered, %llu duplicates, %llu stale, "
             "%llu republished, %llu rejected setpoints, %llu timeout holds, sim time %.2f s%s",
             v->name.empty() ? "/" : v->name.c_str(), when, static_cast<unsigned long long>(c.steps),
             static_cast<unsigned long long>(c.resets), static_cast<unsigned long long>(c.answered),
             static_cast<unsigned long long>(c.duplicates), static_cast<unsigned long long>(c.stale),
             static_cast<unsigned long long>(c.republished),
             static_cast<unsigned long long>(v->sim->rejectedSetpoints()),
             static_cast<unsigned long long>(c.holds), v->sim->time_s(), vizCost(c).c_str());
  }
  if (params_.mode != SimMode::kRealtime) return;
  ROS_INFO("uav_sim %s: %llu realtime control periods, %llu overruns (%llu ticks late, %llu periods skipped)",
           when, static_cast<unsigned long long>(slots_.ticks() + slots_.skipped()),
           static_cast<unsigned long long>(slots_.overruns()), static_cast<unsigned long long>(slots_.late()),
           static_cast<unsigned long long>(slots_.skipped()));
}

}  // namespace uav_sim
