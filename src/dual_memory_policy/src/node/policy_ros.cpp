#include "policy_ros.hpp"

#include "ros_conversions.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr double kWatchdogRate_hz = 20.0;
constexpr double kCollectPeriod_s = 1.0;
constexpr char kMapFrame[] = "map";

void warnDropped(WallThrottle& throttle, const char* what, const std::string& why, uint64_t n) {
  if (throttle.ready()) {
    ROS_WARN("policy_node: %s dropped: %s (%llu dropped so far)", what, why.c_str(),
             static_cast<unsigned long long>(n));
  }
}

}  // namespace

PolicyRos::PolicyRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh),
      pnh_(pnh),
      params_(readPolicyNodeParams(pnh)),
      producer_(params_.stream ? std::make_unique<StreamProducer>(params_) : nullptr),
      swap_(initialModel()),
      sampler_(samplerSeed(params_.seed)),
      tf_listener_(tf_buffer_),
      sync_(params_.stream || params_.wait_for_episode),
      sensors_(params_.sensor_timeout_s),
      rules_(swap_.current()->policy.config().t_max, params_.stream, params_.enabled),
      action_scale_(params_.action_scale),
      latency_(static_cast<size_t>(params_.latency_window), params_.overrun_threshold_s),
      reload_spinner_(1, &reload_queue_) {
  for (const std::string& name : unknownPolicyNodeParams(pnh_)) {
    ROS_WARN("policy_node: unknown parameter %s/%s ignored", pnh_.getNamespace().c_str(),
             name.c_str());
  }
  if (params_.goal_map_m) goal_ = GoalPoint{kMapFrame, *params_.goal_map_m};
  const std::string prefix = framePrefix(nh_, pnh_, params_);
  odom_frame_ = prefix.empty() ? "odom" : prefix + "/odom";
  base_stabilized_frame_ = prefix.empty() ? "base_stabilized" : prefix + "/base_stabilized";
  const LoadedPolicy& model = *swap_.current();
  active_version_ = model.policy.config().policy_version;
  record_.sizeLstm(model.policy.config().lstmStateSize());
  connect();
  if (producer_) {
    producer_->start(model, &swap_, &reload_queue_, reinterpret_cast<uint64_t>(this),
                     [this] { onStreamWake(); });
    stream_ = &producer_->stream();
  }
  reload_spinner_.start();

  ROS_INFO("policy_node: %s from %s, mode %s, %s, action scale %g, frames %s -> %s, sensor timeout %.2f s, goal %s",
           describe(model).c_str(), model.path.c_str(), modeName(params_.mode),
           rules_.enabled() ? "enabled" : "disabled until ~enable", action_scale_, odom_frame_.c_str(),
           base_stabilized_frame_.c_str(), params_.sensor_timeout_s,
           params_.goal_map_m ? "from ~goal or the goal topic (without an episode topic)"
                              : "from the episode topic, else the goal topic");
}

PolicyRos::~PolicyRos() {
  // Nothing may post to the queues once this object goes: the follower first, then the
  // reload thread (its loads post wake-ups), then what is still queued.
  if (producer_) producer_->stopFollowing();
  // The reload queue must stop before the service and timer that post to it go away.
  reload_spinner_.stop();
  reload_srv_.shutdown();
  collect_timer_.stop();
  const uint64_t owner = reinterpret_cast<uint64_t>(this);
  reload_queue_.removeByID(owner);
  ros::getGlobalCallbackQueue()->removeByID(owner);
  if (stream_) stream_->flush();
  ROS_INFO("policy_node: %s", diagnosticFields(latency_.summary()).counterSummary().c_str());
}

// ---- control thread -----------------------------------------------------------------------------

void PolicyRos::onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
  const std::string error = scanError(*msg);
  if (!error.empty()) {
    warnDropped(scan_throttle_, "scan", error, ++counters_.dropped_scans);
    return;
  }
  sensors_.scanReceived(receiptNs(msg->header.stamp));
  if (sync_.scanArrived(stampNs(msg->header.stamp))) answerScan(std::move(pending_scan_), true);
  pending_scan_ = msg;
  pending_received_ = std::chrono::steady_clock::now();
  answerPending();
}

void PolicyRos::onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  const std::optional<VehicleView> vehicle = vehicleView(*msg);
  if (!vehicle) {
    warnDropped(odom_throttle_, "odometry", "non-finite position, velocity or orientation",
                ++counters_.bad_odometry);
    return;
  }
  sensors_.odometryReceived(receiptNs(msg->header.stamp));
  vehicle_ = vehicle;
  sync_.odometryArrived(stampNs(msg->header.stamp));
  answerPending();
}

void PolicyRos::onEpisode(const uav_nav_msgs::EpisodeStep::ConstPtr& msg) {
  sync_.episodeArrived(episodeMessage(*msg));
  answerPending();
}

bool PolicyRos::onEnable(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
  res.success = true;
  res.message = setEnabled(req.data);
  reconfigure_->updateConfig(currentConfig());  // reconfigure clients see the new state
  return true;
}

std::string PolicyRos::setEnabled(bool enabled) {
  if (rules_.setEnabled(enabled, sensors_.silent())) setpoint_pub_.publish(answer_msg_);
  std::string message = rules_.enabled() ? "enabled: publishing setpoints" : "disabled: publishing nothing";
  ROS_INFO("policy_node: %s", message.c_str());
  return message;
}

void PolicyRos::onReconfigure(PolicyNodeConfig& config, uint32_t) {
  const std::string error = actionScaleError(config.action_scale, params_.stream);
  if (!error.empty()) {
    ROS_WARN("policy_node: reconfigure refused: %s; nothing changed", error.c_str());
    config = currentConfig();
    return;
  }
  if (config.action_scale != action_scale_) {
    action_scale_ = config.action_scale;
    ROS_INFO("policy_node: action scale %g: setpoints are the policy's x %g", action_scale_, action_scale_);
  }
  if (config.enabled != rules_.enabled()) setEnabled(config.enabled);
}

PolicyNodeConfig PolicyRos::currentConfig() const {
  PolicyNodeConfig c = PolicyNodeConfig::__getDefault__();
  c.enabled = rules_.enabled();
  c.action_scale = action_scale_;
  return c;
}

void PolicyRos::onGoal(const geometry_msgs::PoseStamped::ConstPtr& msg) {
  const geometry_msgs::Point& p = msg->pose.position;
  const std::string error = goalError(msg->header.frame_id, p.x, p.y, p.z);
  if (!error.empty()) {
    if (goal_msg_throttle_.ready()) ROS_WARN("policy_node: goal ignored: %s", error.c_str());
    return;
  }
  const GoalPoint goal{msg->header.frame_id, Eigen::Vector3d(p.x, p.y, p.z)};
  if (goal_ && goal_->frame == goal.frame && goal_->point_m == goal.point_m) return;  // repeated
  goal_ = goal;
  // The policy learnt one goal per episode: a new goal starts its memory afresh.
  resetMemory();
  ROS_INFO("policy_node: new goal (%.2f, %.2f, %.2f) in %s; memory reset", p.x, p.y, p.z, goal.frame.c_str());
}

bool PolicyRos::onResetMemory(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  resetMemory();
  res.success = true;
  res.message = "memory reset: the next step starts like an episode's first";
  ROS_INFO("policy_node: %s", res.message.c_str());
  return true;
}

void PolicyRos::answerPending() {
  if (sync_.takeReady()) answerScan(std::move(pending_scan_), false);
}

void PolicyRos::answerScan(sensor_msgs::LaserScan::ConstPtr scan, bool unsynced) {
  const ros::Time stamp = scan->header.stamp;
  const int64_t stamp_ns = stampNs(stamp);
  if (unsynced && sync_throttle_.ready()) {
    ROS_WARN("policy_node: scan %.3f answered without its own odometry/episode message "
             "(%llu so far)", stamp.toSec(), static_cast<unsigned long long>(sync_.unsynced()));
  }
  if (rules_.isDuplicate(stamp_ns)) {
    if (rules_.republishesLast()) setpoint_pub_.publish(answer_msg_);
    return;
  }
  const EpisodeMessage* episode_msg = sync_.episodeFor(stamp_ns);
  std::optional<EpisodeInfo> episode;
  std::optional<GoalPoint> goal = goal_;
  if (episode_msg) {
    episode = episode_msg->info;
    goal = GoalPoint{kMapFrame, episode_msg->goal_map_m};
  }
  const bool terminal = episode && episode->done;
  if (rules_.joinsOutcome(stamp_ns)) {
    producer_->joinOutcome(stamp, sync_.exactEpisode(stamp_ns), vehicle_);
  }
  if (rules_.adoptsModel(terminal)) adoptPendingModel();
  const SensorWatch::Answering sensors = sensors_.answering(stampNs(ros::Time::now()));
  if (sensors == SensorWatch::Answering::kSilent) return;  // the watchdog sends zeros
  if (sensors == SensorWatch::Answering::kResumed) {
    resetMemory();
    ROS_INFO("policy_node: sensors back; memory reset");
  }
  Eigen::Vector3d goal_odom;
  if (!goalInOdom(goal, &goal_odom)) {
    answer(stamp, Action{}, true);
    return;
  }
  if (rules_.withholds(stamp_ns, rules_.streamed(terminal) && !stream_->mayAct())) {
    withheld_scan_ = std::move(scan);  // onStreamWake answers it
    return;
  }
  withheld_scan_.reset();
  stepPolicy(*scan, episode, terminal, goal_odom);
}

void PolicyRos::stepPolicy(const sensor_msgs::LaserScan& scan,
                           const std::optional<EpisodeInfo>& episode, bool terminal,
                           const Eigen::Vector3d& goal_odom) {
  Policy& policy = swap_.current()->policy;
  const ModelConfig& config = policy.config();
  const bool stream_break =
      rules_.streamed(terminal) && episode && stream_->needsMemoryReset(*episode);
  const bool reset = rules_.resetsBeforeStep(episode, policy.stepIndex(), stream_break);
  if (reset) policy.reset();
  buildObservation(scanView(scan), *vehicle_, goal_odom, config.action_limits, config.obs_version,
                   record_.obs);
  const bool finite = stepAndRecord(
      policy, params_.mode == PolicyMode::kExplore ? &sampler_ : nullptr, record_);
  const StepVerdict verdict =
      rules_.stepped(stampNs(scan.header.stamp), episode, terminal, reset, finite);
  record_.stamp_ns = stampNs(scan.header.stamp);
  record_.policy_version = config.policy_version;
  record_.episode = episode;
  record_.memory_reset = verdict.memory_reset;
  record_.memory_start_step = rules_.memoryStartStep();
  if (verdict.to_stream == StepVerdict::ToStream::kTerminalValue) {
    stream_->terminalValue(record_.value);
  } else if (verdict.to_stream == StepVerdict::ToStream::kActed) {
    stream_->acted(record_);
  }

  if (verdict.publish_zero) {
    if (nonfinite_throttle_.ready()) {
      ROS_WARN("policy_node: non-finite network output (u %g %g %g %g, value %g): "
               "zero-velocity setpoint, memory reset (%llu so far)",
               record_.u[0], record_.u[1], record_.u[2], record_.u[3], record_.value,
               static_cast<unsigned long long>(rules_.counters().nonfinite_outputs));
    }
    policy.reset();
    answer(scan.header.stamp, Action{}, true);
    return;
  }
  if (verdict.gap && gap_throttle_.ready()) {
    // Reported, not repaired: the memory cannot be rebuilt from observations it never saw.
    ROS_WARN("policy_node: episode %u reached step %u without its previous step reaching the "
             "policy; the memory runs on across the gap (%llu gaps so far)",
             episode->episode_id, episode->step, static_cast<unsigned long long>(rules_.gaps()));
  }
  answer(scan.header.stamp, scaledSetpoint(actionToSetpoint(record_.u, config.action_limits), action_scale_),
         false);
  if (record_latency_) {
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - pending_received_;
    latency_.add(dt.count());
  }
}

bool PolicyRos::goalInOdom(const std::optional<GoalPoint>& goal, Eigen::Vector3d* goal_odom) {
  if (!goal) {
    if (goal_throttle_.ready()) {
      ROS_WARN("policy_node: no goal (no episode topic, no goal message and no ~goal): "
               "zero-velocity setpoint");
    }
    return false;
  }
  geometry_msgs::TransformStamped t;
  try {
    t = tf_buffer_.lookupTransform(odom_frame_, goal->frame, ros::Time(0));
  } catch (const tf2::TransformException& e) {
    if (goal_throttle_.ready()) {
      ROS_WARN("policy_node: cannot move the goal from %s into %s (%s): zero-velocity setpoint",
               goal->frame.c_str(), odom_frame_.c_str(), e.what());
    }
    return false;
  }
  *goal_odom = transformed(t.transform, goal->point_m);
  return true;
}

void PolicyRos::adoptPendingModel() {
  if (!swap_.adoptPending()) return;
  ++counters_.swaps;
  const LoadedPolicy& model = *swap_.current();
  const ModelConfig& c = model.policy.config();
  active_version_ = c.policy_version;
  rules_.setTMax(c.t_max);
  // The new weights continue the episode's memory (LSTM state kept, attention rebuilt from the
  // last observations), so a streamed chunk after the swap still says where the memory began;
  // only a model whose memory layout differs starts afresh.
  const bool kept = swap_.keptMemory();
  if (!kept) rules_.memoryReset();
  record_.sizeLstm(c.lstmStateSize());
  if (stream_ && model.announced) stream_->onPolicyAdopted(*model.announced, c.lstmStateSize());
  ROS_INFO("policy_node: now flying %s from %s (%s)", describe(model).c_str(), model.path.c_str(),
           kept ? "memory carried over" : "memory reset: its memory layout differs");
}

void PolicyRos::resetMemory() {
  swap_.current()->reset();
  rules_.memoryReset();
}

void PolicyRos::onStreamWake() {
  producer_->onWake();
  if (!withheld_scan_) return;  // the next scan adopts a new version
  record_latency_ = false;
  answerScan(withheld_scan_, false);
  record_latency_ = true;
}

void PolicyRos::answer(const ros::Time& stamp, const Action& setpoint, bool zero) {
  fillSetpoint(answer_msg_, base_stabilized_frame_, stamp, setpoint);
  if (!rules_.answered(zero)) {
    if (params_.zero_when_disabled) publishZero(stamp);
    return;
  }
  setpoint_pub_.publish(answer_msg_);
  if (viz_pub_.getNumSubscribers() > 0) {
    fillVelocityArrow(viz_msg_, answer_msg_);
    viz_pub_.publish(viz_msg_);
  }
}

void PolicyRos::publishZero(const ros::Time& stamp) {
  fillSetpoint(watchdog_msg_, base_stabilized_frame_, stamp, Action{});
  setpoint_pub_.publish(watchdog_msg_);
}

void PolicyRos::onWatchdog(const ros::SteadyTimerEvent&) {
  if (stream_) stream_->reportStatus();  // repeats the quota-used status while it waits
  const std::string why = sensors_.watchdog(stampNs(ros::Time::now()));
  if (why.empty()) return;
  if (silence_throttle_.ready()) {
    ROS_WARN("policy_node: %s (timeout %.2f s): zero-velocity setpoints%s", why.c_str(),
             params_.sensor_timeout_s,
             rules_.enabled() || params_.zero_when_disabled ? "" : " (disabled: not published)");
  }
  if (!rules_.watchdogZero() && !params_.zero_when_disabled) return;
  publishZero(ros::Time::now());
}

void PolicyRos::onDiagnostics(const ros::SteadyTimerEvent&) {
  const LatencySummary lat = latency_.summary();
  const Health health{rules_.withholding(), sensors_.silent(), rules_.nonfiniteSinceLastReport(),
                      lat.window_overruns > 0};
  diagnostic_msgs::DiagnosticStatus status;
  status.name = ros::this_node::getName() + ": policy";
  status.hardware_id = base_stabilized_frame_;
  status.message = statusMessage(modeName(params_.mode), rules_.enabled(),
                                 swap_.current()->policy.config().policy_version, health);
  status.level = diagnosticLevel(healthLevel(health));
  appendValues(status, diagnosticFields(lat));

  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  array.status.push_back(std::move(status));
  diagnostics_pub_.publish(array);
}

DiagnosticFields PolicyRos::diagnosticFields(const LatencySummary& lat) const {
  const LoadedPolicy& model = *swap_.current();
  const ModelConfig& c = model.policy.config();
  const AnswerCounters& a = rules_.counters();
  DiagnosticFields f;
  f.text("mode", modeName(params_.mode));
  f.flag("enabled", rules_.enabled());
  f.number("policy_version", c.policy_version);
  f.text("weights", model.path);
  f.text("weights_sha256", model.sha256_hex);
  f.text("variant", variantLabel(c));
  f.number("latency_window_ticks", lat.samples);
  f.number("latency_median_us", lat.median_s * 1e6);
  f.number("latency_p99_us", lat.p99_s * 1e6);
  f.number("latency_max_us", lat.max_s * 1e6);
  f.number("overrun_threshold_ms", latency_.overrunThreshold_s() * 1e3);
  f.number("overruns_window", lat.window_overruns);
  f.counter("overruns_total", lat.total_overruns);
  f.counter("steps", a.steps);
  f.counter("setpoints", a.published);
  f.counter("zero_setpoints", a.zero_setpoints);
  f.counter("dropped_scans", counters_.dropped_scans);
  f.counter("bad_odometry", counters_.bad_odometry);
  f.counter("unsynced_scans", sync_.unsynced());
  f.counter("duplicate_scans", a.duplicate_scans);
  f.counter("nonfinite_outputs", a.nonfinite_outputs);
  f.counter("sensor_timeouts", sensors_.timeouts());
  f.counter("memory_resets", a.memory_resets);
  f.counter("memory_gaps", rules_.gaps());
  f.counter("swaps", counters_.swaps);
  f.counter("reloads_ok", reloads_ok_.load());
  f.counter("reloads_failed", reloads_failed_.load());
  f.number("last_value", record_.value);
  f.flag("stream", stream_ != nullptr);
  if (producer_) producer_->addFields(f, rules_.withholding(), rules_.counters().withheld_scans);
  return f;
}

// ---- ~reload_weights thread ---------------------------------------------------------------------

bool PolicyRos::onReloadWeights(uav_nav_msgs::ReloadWeights::Request& req,
                                uav_nav_msgs::ReloadWeights::Response& res) {
  const ReloadReply r = reloadWeights(req.path, params_.stream, active_version_.load(), swap_);
  res.success = r.success;
  res.version = static_cast<uint32_t>(r.version);
  res.message = r.message;
  ++(r.success ? reloads_ok_ : reloads_failed_);
  if (r.success) {
    ROS_INFO("policy_node: reload_weights %s: %s", req.path.c_str(), r.message.c_str());
  } else {
    ROS_WARN("policy_node: reload_weights %s", r.message.c_str());
  }
  return true;
}

void PolicyRos::onCollectRetired(const ros::SteadyTimerEvent&) { swap_.collectRetired(); }

// ---- construction -------------------------------------------------------------------------------

std::unique_ptr<LoadedPolicy> PolicyRos::initialModel() {
  if (!params_.weights.empty()) return loadPolicy(params_.weights);
  return producer_->firstModel();  // ~weights is required unless streaming
}

void PolicyRos::connect() {
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  setpoint_pub_ = nh_.advertise<geometry_msgs::TwistStamped>("mavros/setpoint_velocity/cmd_vel", 10);
  diagnostics_pub_ = ros::NodeHandle().advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  viz_pub_ = pnh_.advertise<visualization_msgs::Marker>("viz", 10);
  // Small scan queue: a late scan is worth less than the next one.
  scan_sub_ = nh_.subscribe("scan", 2, &PolicyRos::onScan, this, hints);
  odom_sub_ = nh_.subscribe("mavros/local_position/odom", 20, &PolicyRos::onOdometry, this, hints);
  episode_sub_ = nh_.subscribe("episode", 10, &PolicyRos::onEpisode, this, hints);
  goal_sub_ = nh_.subscribe("goal", 10, &PolicyRos::onGoal, this);
  enable_srv_ = pnh_.advertiseService("enable", &PolicyRos::onEnable, this);
  reset_memory_srv_ = pnh_.advertiseService("reset_memory", &PolicyRos::onResetMemory, this);
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<PolicyNodeConfig>>(reconfigure_mutex_, pnh_);
  reconfigure_->updateConfig(currentConfig());  // the validated parameters, not the server's clamped copy
  reconfigure_->setCallback([this](PolicyNodeConfig& c, uint32_t level) { onReconfigure(c, level); });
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
}

}  // namespace node
}  // namespace dual_memory_policy
