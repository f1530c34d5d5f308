#include "policy_ros.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <utility>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr double kWatchdogRate_hz = 20.0;
constexpr double kCollectPeriod_s = 1.0;
constexpr char kMapFrame[] = "map";

std::unique_ptr<LoadedPolicy> loadPolicy(const std::string& path) {
  return std::make_unique<LoadedPolicy>(WeightFile::load(path), path);
}

uint64_t samplerSeed(uint64_t seed) {
  if (seed != 0) return seed;
  std::random_device rd;
  return (static_cast<uint64_t>(rd()) << 32) ^ rd();
}

bool finite(const geometry_msgs::Point& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
bool finite(const geometry_msgs::Vector3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// When a sensor message counts as received. On sim time the stamp is the simulator's clock when
// it published; our view of /clock (updated on roscpp's own thread) can lag behind the messages
// by several lockstep steps under load, which would look like silence. On wall time only the
// receipt counts: a real sensor's stamps may be skewed.
ros::Time receiptTime(const ros::Time& stamp) {
  const ros::Time now = ros::Time::now();
  return ros::Time::isSimTime() && stamp > now ? stamp : now;
}

std::string describe(const LoadedPolicy& m) {
  const ModelConfig& c = m.policy.config();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s%s%s, W=%d, t_max=%d, version %llu, sha256 %.12s...",
                variantName(c.variant), c.variant == Variant::kDual ? "/" : "",
                c.variant == Variant::kDual ? fusionName(c.fusion) : "", c.window, c.t_max,
                static_cast<unsigned long long>(c.policy_version), m.sha256_hex.c_str());
  return buf;
}

void addValue(diagnostic_msgs::DiagnosticStatus& status, const std::string& key,
              const std::string& value) {
  diagnostic_msgs::KeyValue kv;
  kv.key = key;
  kv.value = value;
  status.values.push_back(std::move(kv));
}

template <typename T>
void addNumber(diagnostic_msgs::DiagnosticStatus& status, const std::string& key, T value) {
  addValue(status, key, std::to_string(value));
}

}  // namespace

PolicyRos::PolicyRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh),
      pnh_(pnh),
      params_(readPolicyNodeParams(pnh)),
      swap_(loadPolicy(params_.weights)),
      sampler_(samplerSeed(params_.seed)),
      memory_rule_(swap_.current()->policy.config().t_max),
      tf_listener_(tf_buffer_),
      enabled_(params_.enabled),
      latency_(static_cast<size_t>(params_.latency_window), params_.overrun_threshold_s),
      reload_spinner_(1, &reload_queue_) {
  for (const std::string& name : unknownPolicyNodeParams(pnh_)) {
    ROS_WARN("policy_node: unknown parameter %s/%s ignored", pnh_.getNamespace().c_str(),
             name.c_str());
  }
  std::string prefix = params_.frame_prefix;
  if (!pnh_.hasParam("frame_prefix")) {
    prefix = nh_.getNamespace();
    while (!prefix.empty() && prefix.front() == '/') prefix.erase(0, 1);
  }
  odom_frame_ = prefix.empty() ? "odom" : prefix + "/odom";
  base_stabilized_frame_ = prefix.empty() ? "base_stabilized" : prefix + "/base_stabilized";

  const LoadedPolicy& model = *swap_.current();
  active_version_ = model.policy.config().policy_version;
  const int lstm = model.policy.config().hasLstm() ? model.policy.config().lstm_hidden : 0;
  record_.lstm_h_before.resize(static_cast<size_t>(lstm));
  record_.lstm_c_before.resize(static_cast<size_t>(lstm));

  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  setpoint_pub_ = nh_.advertise<geometry_msgs::TwistStamped>("mavros/setpoint_velocity/cmd_vel", 10);
  diagnostics_pub_ = ros::NodeHandle().advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  // Small scan queue: a late scan is worth less than the next one.
  scan_sub_ = nh_.subscribe("scan", 2, &PolicyRos::onScan, this, hints);
  odom_sub_ = nh_.subscribe("mavros/local_position/odom", 20, &PolicyRos::onOdometry, this, hints);
  episode_sub_ = nh_.subscribe("episode", 10, &PolicyRos::onEpisode, this, hints);
  enable_srv_ = pnh_.advertiseService("enable", &PolicyRos::onEnable, this);
  // Silence is measured in ROS time, but the check runs on the wall clock: on sim time a
  // ROS-time timer would fire once per lockstep step (thousands per second) for nothing, and a
  // paused simulator stops ROS time, so no false silence arises either way.
  watchdog_timer_ = nh_.createSteadyTimer(ros::WallDuration(1.0 / kWatchdogRate_hz),
                                          &PolicyRos::onWatchdog, this);
  diagnostics_timer_ = nh_.createSteadyTimer(ros::WallDuration(params_.diagnostics_period_s),
                                             &PolicyRos::onDiagnostics, this);

  ros::NodeHandle reload_nh(pnh_);
  reload_nh.setCallbackQueue(&reload_queue_);
  reload_srv_ = reload_nh.advertiseService("reload_weights", &PolicyRos::onReloadWeights, this);
  collect_timer_ = reload_nh.createSteadyTimer(ros::WallDuration(kCollectPeriod_s),
                                               &PolicyRos::onCollectRetired, this);
  reload_spinner_.start();

  ROS_INFO("policy_node: %s from %s, mode %s, %s, frames %s -> %s, sensor timeout %.2f s, goal %s",
           describe(model).c_str(), params_.weights.c_str(), modeName(params_.mode),
           enabled_ ? "enabled" : "disabled until ~enable", odom_frame_.c_str(),
           base_stabilized_frame_.c_str(), params_.sensor_timeout_s,
           params_.goal_map_m ? "from ~goal (used without an episode topic)" : "from the episode topic");
}

PolicyRos::~PolicyRos() {
  // The reload queue must stop before the service and timer that post to it go away.
  reload_spinner_.stop();
  reload_srv_.shutdown();
  collect_timer_.stop();
  ROS_INFO("policy_node: %llu steps, %llu setpoints, %llu zero setpoints, %llu dropped scans, "
           "%llu unsynced, %llu non-finite outputs, %llu sensor timeouts, %llu swaps, %llu gaps",
           static_cast<unsigned long long>(counters_.steps),
           static_cast<unsigned long long>(counters_.published),
           static_cast<unsigned long long>(counters_.zero_setpoints),
           static_cast<unsigned long long>(counters_.dropped_scans),
           static_cast<unsigned long long>(counters_.unsynced_scans),
           static_cast<unsigned long long>(counters_.nonfinite_outputs),
           static_cast<unsigned long long>(counters_.sensor_timeouts),
           static_cast<unsigned long long>(counters_.swaps),
           static_cast<unsigned long long>(memory_rule_.gaps()));
}

// ---- control thread -----------------------------------------------------------------------------

void PolicyRos::onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
  const std::string error =
      scanGeometryError(static_cast<int>(msg->ranges.size()), msg->angle_min,
                        msg->angle_increment, msg->range_min, msg->range_max);
  if (!error.empty()) {
    ++counters_.dropped_scans;
    if (scan_throttle_.ready()) {
      ROS_WARN("policy_node: scan dropped: %s (%llu dropped so far)", error.c_str(),
               static_cast<unsigned long long>(counters_.dropped_scans));
    }
    return;
  }
  last_scan_rx_ = receiptTime(msg->header.stamp);
  if (pending_scan_) {
    // A newer scan came before the older one's odometry or episode message: answer it now.
    ++counters_.unsynced_scans;
    answerScan(*pending_scan_, true);
    pending_scan_.reset();
  }
  pending_scan_ = msg;
  pending_received_ = std::chrono::steady_clock::now();
  if (odom_ && odom_->stamp == msg->header.stamp) stamps_alike_ = true;
  tryAnswerPending();
}

void PolicyRos::onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  const geometry_msgs::Quaternion& q = msg->pose.pose.orientation;
  const Eigen::Quaterniond orientation(q.w, q.x, q.y, q.z);
  const double norm = orientation.norm();
  if (!finite(msg->pose.pose.position) || !finite(msg->twist.twist.linear) ||
      !std::isfinite(norm) || norm < 1e-6) {
    ++counters_.bad_odometry;
    if (odom_throttle_.ready()) {
      ROS_WARN("policy_node: odometry dropped: non-finite position, velocity or orientation "
               "(%llu dropped so far)", static_cast<unsigned long long>(counters_.bad_odometry));
    }
    return;
  }
  last_odom_rx_ = receiptTime(msg->header.stamp);
  OdomSample sample;
  sample.stamp = msg->header.stamp;
  sample.vehicle.orientation = orientation.normalized();
  const geometry_msgs::Vector3& v = msg->twist.twist.linear;
  sample.vehicle.linear_velocity_body_mps = Eigen::Vector3d(v.x, v.y, v.z);
  const geometry_msgs::Point& p = msg->pose.pose.position;
  sample.vehicle.position_m = Eigen::Vector3d(p.x, p.y, p.z);
  odom_ = sample;
  if (pending_scan_ && pending_scan_->header.stamp == sample.stamp) stamps_alike_ = true;
  tryAnswerPending();
}

void PolicyRos::onEpisode(const uav_nav_msgs::EpisodeStep::ConstPtr& msg) {
  episodes_seen_ = true;
  episodes_[episode_next_] = msg;
  episode_next_ = (episode_next_ + 1) % episodes_.size();
  tryAnswerPending();
}

bool PolicyRos::onEnable(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
  const bool was_enabled = enabled_;
  enabled_ = req.data;
  if (enabled_ && !was_enabled && have_answer_ && !answer_published_ && !silent_) {
    // The latest scan was answered while disabled; a lockstep simulator still waits for it.
    setpoint_pub_.publish(answer_msg_);
    answer_published_ = true;
    ++counters_.published;
  }
  res.success = true;
  res.message = enabled_ ? "enabled: publishing setpoints" : "disabled: publishing nothing";
  ROS_INFO("policy_node: %s", res.message.c_str());
  return true;
}

void PolicyRos::tryAnswerPending() {
  if (!pending_scan_ || !odom_) return;
  const ros::Time stamp = pending_scan_->header.stamp;
  // Where odometry and episode carry the scan's stamp, wait for both (they travel on other
  // connections, so they may arrive after the scan); a newer stamp means ours was missed.
  if (stamps_alike_ && odom_->stamp < stamp) return;
  if (episodes_seen_) {
    const auto& newest = episodes_[(episode_next_ + episodes_.size() - 1) % episodes_.size()];
    if (newest->header.stamp < stamp) return;
  }
  sensor_msgs::LaserScan::ConstPtr scan = std::move(pending_scan_);
  pending_scan_.reset();
  answerScan(*scan, false);
}

bool PolicyRos::sensorsSilent(const ros::Time& now, std::string* why) const {
  char buf[96];
  const double timeout = params_.sensor_timeout_s;
  if (last_scan_rx_.isZero()) {
    *why = "no valid scan received yet";
  } else if ((now - last_scan_rx_).toSec() > timeout) {
    std::snprintf(buf, sizeof(buf), "no valid scan for %.2f s", (now - last_scan_rx_).toSec());
    *why = buf;
  } else if (last_odom_rx_.isZero()) {
    *why = "no valid odometry received yet";
  } else if ((now - last_odom_rx_).toSec() > timeout) {
    std::snprintf(buf, sizeof(buf), "no valid odometry for %.2f s", (now - last_odom_rx_).toSec());
    *why = buf;
  } else {
    return false;
  }
  return true;
}

std::optional<EpisodeInfo> PolicyRos::episodeFor(const ros::Time& stamp,
                                                 Eigen::Vector3d* goal_map) const {
  if (!episodes_seen_) return std::nullopt;
  // The message with the scan's stamp, else the newest (the sim sends none while nothing
  // changes, e.g. after a final step without auto reset).
  const uav_nav_msgs::EpisodeStep* chosen = nullptr;
  for (size_t k = 1; k <= episodes_.size(); ++k) {
    const auto& m = episodes_[(episode_next_ + episodes_.size() - k) % episodes_.size()];
    if (!m) break;
    if (chosen == nullptr) chosen = m.get();
    if (m->header.stamp == stamp) {
      chosen = m.get();
      break;
    }
  }
  EpisodeInfo info;
  info.episode_id = chosen->episode_id;
  info.step = chosen->step;
  info.done = chosen->terminated || chosen->truncated;
  *goal_map = Eigen::Vector3d(chosen->goal.x, chosen->goal.y, chosen->goal.z);
  return info;
}

bool PolicyRos::goalInOdom(const Eigen::Vector3d& goal_map, Eigen::Vector3d* goal_odom) {
  geometry_msgs::TransformStamped t;
  try {
    t = tf_buffer_.lookupTransform(odom_frame_, kMapFrame, ros::Time(0));
  } catch (const tf2::TransformException& e) {
    if (goal_throttle_.ready()) {
      ROS_WARN("policy_node: cannot move the goal from %s into %s (%s): zero-velocity setpoint",
               kMapFrame, odom_frame_.c_str(), e.what());
    }
    return false;
  }
  const geometry_msgs::Quaternion& q = t.transform.rotation;
  const geometry_msgs::Vector3& p = t.transform.translation;
  *goal_odom = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized() * goal_map +
               Eigen::Vector3d(p.x, p.y, p.z);
  return true;
}

void PolicyRos::adoptPendingModel() {
  if (!swap_.adoptPending()) return;
  ++counters_.swaps;
  ++counters_.memory_resets;
  const LoadedPolicy& model = *swap_.current();
  const ModelConfig& c = model.policy.config();
  active_version_ = c.policy_version;
  memory_rule_.setTMax(c.t_max);
  memory_rule_.memoryReset();
  const size_t lstm = c.hasLstm() ? static_cast<size_t>(c.lstm_hidden) : 0;
  record_.lstm_h_before.resize(lstm);
  record_.lstm_c_before.resize(lstm);
  ROS_INFO("policy_node: now flying %s from %s (memory reset)", describe(model).c_str(),
           model.path.c_str());
}

void PolicyRos::resetMemory() {
  swap_.current()->reset();
  memory_rule_.memoryReset();
  ++counters_.memory_resets;
}

void PolicyRos::answerScan(const sensor_msgs::LaserScan& scan, bool unsynced) {
  const ros::Time stamp = scan.header.stamp;
  if (unsynced && sync_throttle_.ready()) {
    ROS_WARN("policy_node: scan %.3f answered without its own odometry/episode message "
             "(%llu so far)", stamp.toSec(), static_cast<unsigned long long>(counters_.unsynced_scans));
  }
  if (!last_answered_stamp_.isZero() && stamp == last_answered_stamp_) {
    // The same observation again (a republished first scan): answer it the same way, but do
    // not step the memory twice.
    ++counters_.duplicate_scans;
    if (enabled_ && have_answer_) setpoint_pub_.publish(answer_msg_);
    return;
  }
  adoptPendingModel();
  std::string why;
  if (sensorsSilent(ros::Time::now(), &why)) return;  // the watchdog sends zeros
  if (silent_) {
    silent_ = false;
    resetMemory();  // the memory's steps are 50 ms apart; a silence breaks that
    ROS_INFO("policy_node: sensors back; memory reset");
  }

  Eigen::Vector3d goal_map;
  const std::optional<EpisodeInfo> episode = episodeFor(stamp, &goal_map);
  if (!episode) {
    if (!params_.goal_map_m) {
      if (goal_throttle_.ready()) {
        ROS_WARN("policy_node: no goal (no episode topic and no ~goal): zero-velocity setpoint");
      }
      answer(stamp, Action{}, true);
      return;
    }
    goal_map = *params_.goal_map_m;
  }
  Eigen::Vector3d goal_odom;
  if (!goalInOdom(goal_map, &goal_odom)) {
    answer(stamp, Action{}, true);
    return;
  }

  LoadedPolicy& model = *swap_.current();
  Policy& policy = model.policy;
  const ModelConfig& config = policy.config();
  const bool reset = memory_rule_.needsReset(episode, policy.stepIndex());
  if (reset) {
    policy.reset();
    ++counters_.memory_resets;
  }
  const ScanView view{scan.ranges.data(), static_cast<int>(scan.ranges.size()), scan.angle_min,
                      scan.angle_increment, scan.range_min, scan.range_max};
  buildObservation(view, odom_->vehicle, goal_odom, config.action_limits, record_.obs);
  if (!record_.lstm_h_before.empty()) {
    Eigen::Map<Eigen::VectorXf>(record_.lstm_h_before.data(), record_.lstm_h_before.size()) =
        policy.lstmHidden();
    Eigen::Map<Eigen::VectorXf>(record_.lstm_c_before.data(), record_.lstm_c_before.size()) =
        policy.lstmCell();
  }
  const PolicyOutput out = policy.step(record_.obs);
  ++counters_.steps;

  record_.stamp_ns = static_cast<int64_t>(stamp.toNSec());
  record_.policy_version = config.policy_version;
  record_.episode = episode;
  const uint64_t gaps_before = memory_rule_.gaps();
  record_.memory_reset = memory_rule_.stepped(episode, reset);
  record_.memory_start_step = memory_rule_.memoryStartStep();
  record_.mean = out.mean;
  record_.log_std = out.log_std;
  record_.value = out.value;
  record_.gate_mean = out.gate_mean;
  record_.u = params_.mode == PolicyMode::kExplore ? sampler_.sample(out) : out.mean;
  record_.log_prob = gaussianLogProb(record_.u, out.mean, out.log_std);
  last_answered_stamp_ = stamp;

  if (!allFinite(record_.u) || !allFinite(out.log_std) || !std::isfinite(out.value)) {
    ++counters_.nonfinite_outputs;
    if (nonfinite_throttle_.ready()) {
      ROS_WARN("policy_node: non-finite network output (u %g %g %g %g, value %g): "
               "zero-velocity setpoint, memory reset (%llu so far)",
               record_.u[0], record_.u[1], record_.u[2], record_.u[3], out.value,
               static_cast<unsigned long long>(counters_.nonfinite_outputs));
    }
    resetMemory();  // a NaN in the LSTM state or the key/value cache would stay there
    answer(stamp, Action{}, true);
    return;
  }
  if (memory_rule_.gaps() != gaps_before && gap_throttle_.ready()) {
    // Reported, not repaired: the memory cannot be rebuilt from observations it never saw.
    ROS_WARN("policy_node: episode %u reached step %u without its previous step reaching the "
             "policy; the memory runs on across the gap (%llu gaps so far)",
             episode->episode_id, episode->step,
             static_cast<unsigned long long>(memory_rule_.gaps()));
  }
  answer(stamp, actionToSetpoint(record_.u, config.action_limits), false);
  recordLatency();
}

void PolicyRos::fillSetpoint(geometry_msgs::TwistStamped& msg, const ros::Time& stamp,
                             const Action& setpoint) const {
  msg.header.frame_id = base_stabilized_frame_;
  msg.header.stamp = stamp;
  msg.twist.linear.x = setpoint[0];
  msg.twist.linear.y = setpoint[1];
  msg.twist.linear.z = setpoint[2];
  msg.twist.angular.x = 0.0;  // PX4 ignores roll and pitch rates in velocity mode
  msg.twist.angular.y = 0.0;
  msg.twist.angular.z = setpoint[3];
}

void PolicyRos::answer(const ros::Time& stamp, const Action& setpoint, bool zero) {
  fillSetpoint(answer_msg_, stamp, setpoint);
  have_answer_ = true;
  answer_published_ = enabled_;
  if (!enabled_) return;
  setpoint_pub_.publish(answer_msg_);
  ++(zero ? counters_.zero_setpoints : counters_.published);
}

void PolicyRos::publishWatchdogZero(const ros::Time& stamp) {
  if (!enabled_) return;
  fillSetpoint(watchdog_msg_, stamp, Action{});
  setpoint_pub_.publish(watchdog_msg_);
  ++counters_.zero_setpoints;
}

void PolicyRos::recordLatency() {
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - pending_received_;
  latency_.add(dt.count());
}

void PolicyRos::onWatchdog(const ros::SteadyTimerEvent&) {
  std::string why;
  if (!sensorsSilent(ros::Time::now(), &why)) return;
  if (!silent_) {
    silent_ = true;
    ++counters_.sensor_timeouts;
  }
  if (silence_throttle_.ready()) {
    ROS_WARN("policy_node: %s (timeout %.2f s): zero-velocity setpoints%s", why.c_str(),
             params_.sensor_timeout_s, enabled_ ? "" : " (disabled: not published)");
  }
  publishWatchdogZero(ros::Time::now());
}

void PolicyRos::onDiagnostics(const ros::SteadyTimerEvent&) {
  const LatencySummary lat = latency_.summary();
  const LoadedPolicy& model = *swap_.current();
  const ModelConfig& c = model.policy.config();

  diagnostic_msgs::DiagnosticStatus status;
  status.name = ros::this_node::getName() + ": policy";
  status.hardware_id = base_stabilized_frame_;
  const bool nonfinite_now = counters_.nonfinite_outputs != nonfinite_at_last_diagnostics_;
  nonfinite_at_last_diagnostics_ = counters_.nonfinite_outputs;
  char msg[160];
  std::snprintf(msg, sizeof(msg), "%s, %s, version %llu%s%s%s", modeName(params_.mode),
                enabled_ ? "enabled" : "disabled", static_cast<unsigned long long>(c.policy_version),
                silent_ ? ", sensors silent: zero setpoints" : "",
                nonfinite_now ? ", non-finite network output" : "",
                lat.window_overruns > 0 ? ", latency overruns" : "");
  status.message = msg;
  status.level = nonfinite_now ? diagnostic_msgs::DiagnosticStatus::ERROR
                 : (silent_ || lat.window_overruns > 0) ? diagnostic_msgs::DiagnosticStatus::WARN
                                                         : diagnostic_msgs::DiagnosticStatus::OK;
  addValue(status, "mode", modeName(params_.mode));
  addValue(status, "enabled", enabled_ ? "true" : "false");
  addNumber(status, "policy_version", c.policy_version);
  addValue(status, "weights", model.path);
  addValue(status, "weights_sha256", model.sha256_hex);
  addValue(status, "variant", c.variant == Variant::kDual
                                  ? std::string("dual/") + fusionName(c.fusion)
                                  : std::string(variantName(c.variant)));
  addNumber(status, "latency_window_ticks", lat.samples);
  addNumber(status, "latency_median_us", lat.median_s * 1e6);
  addNumber(status, "latency_p99_us", lat.p99_s * 1e6);
  addNumber(status, "latency_max_us", lat.max_s * 1e6);
  addNumber(status, "overrun_threshold_ms", latency_.overrunThreshold_s() * 1e3);
  addNumber(status, "overruns_window", lat.window_overruns);
  addNumber(status, "overruns_total", lat.total_overruns);
  addNumber(status, "steps", counters_.steps);
  addNumber(status, "setpoints", counters_.published);
  addNumber(status, "zero_setpoints", counters_.zero_setpoints);
  addNumber(status, "dropped_scans", counters_.dropped_scans);
  addNumber(status, "bad_odometry", counters_.bad_odometry);
  addNumber(status, "unsynced_scans", counters_.unsynced_scans);
  addNumber(status, "duplicate_scans", counters_.duplicate_scans);
  addNumber(status, "nonfinite_outputs", counters_.nonfinite_outputs);
  addNumber(status, "sensor_timeouts", counters_.sensor_timeouts);
  addNumber(status, "memory_resets", counters_.memory_resets);
  addNumber(status, "memory_gaps", memory_rule_.gaps());
  addNumber(status, "swaps", counters_.swaps);
  addNumber(status, "reloads_ok", reloads_ok_.load());
  addNumber(status, "reloads_failed", reloads_failed_.load());
  addNumber(status, "last_value", record_.value);

  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  array.status.push_back(std::move(status));
  diagnostics_pub_.publish(array);
}

// ---- ~reload_weights thread ---------------------------------------------------------------------

bool PolicyRos::onReloadWeights(uav_nav_msgs::ReloadWeights::Request& req,
                                uav_nav_msgs::ReloadWeights::Response& res) {
  try {
    std::unique_ptr<LoadedPolicy> next = loadPolicy(req.path);  // every check, replay included
    const uint64_t version = next->policy.config().policy_version;
    res.message = "accepted " + describe(*next) + "; flying it from the next scan (memory reset)";
    swap_.offer(std::move(next));
    res.success = true;
    res.version = static_cast<uint32_t>(version);
    ++reloads_ok_;
    ROS_INFO("policy_node: reload_weights %s: %s", req.path.c_str(), res.message.c_str());
  } catch (const std::exception& e) {
    res.success = false;
    res.version = static_cast<uint32_t>(active_version_.load());
    res.message = std::string("refused ") + req.path + ": " + e.what() + "; still flying version " +
                  std::to_string(res.version);
    ++reloads_failed_;
    ROS_WARN("policy_node: reload_weights %s", res.message.c_str());
  }
  return true;
}

void PolicyRos::onCollectRetired(const ros::SteadyTimerEvent&) { swap_.collectRetired(); }

}  // namespace node
}  // namespace dual_memory_policy
