#include "policy_ros.hpp"

#include "dual_memory_policy/announced_weights.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <ros/callback_queue_interface.h>

#include <boost/make_shared.hpp>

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

// A function posted onto a roscpp callback queue from another thread.
class FunctionCallback : public ros::CallbackInterface {
 public:
  explicit FunctionCallback(std::function<void()> f) : f_(std::move(f)) {}
  CallResult call() override {
    f_();
    return Success;
  }

 private:
  std::function<void()> f_;
};

StepOutcome outcomeOf(const uav_nav_msgs::EpisodeStep& m) {
  StepOutcome o;
  o.episode_id = m.episode_id;
  o.step = m.step;
  o.reward = static_cast<float>(m.reward);
  o.reward_terms = uav_nav_lcm::rewardTermArray(m.reward_goal, m.reward_collision, m.reward_stability,
                                                 m.reward_smoothness, m.reward_progress);
  o.collided = m.collided;
  o.terminated = m.terminated;
  o.truncated = m.truncated;
  o.reached_goal = m.reached_goal;
  o.out_of_bounds = m.out_of_bounds;
  o.outcome = m.outcome;
  return o;
}

}  // namespace

PolicyRos::PolicyRos(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh),
      pnh_(pnh),
      params_(readPolicyNodeParams(pnh)),
      lcm_key_(params_.stream ? uav_nav_lcm::readKeyFile(params_.lcm_key_file) : uav_nav_lcm::Key{}),
      follower_(makeFollower()),
      swap_(initialModel()),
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
  const int lstm = model.policy.config().lstmStateSize();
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
  if (params_.stream) {
    stream_lcm_ = std::make_unique<lcm::LCM>(params_.lcm_url);
    if (!stream_lcm_->good()) throw std::runtime_error("cannot open LCM " + params_.lcm_url);
    chunk_pub_ = std::make_unique<uav_nav_lcm::LcmChunkPublisher>(
        stream_lcm_.get(), lcm_key_, uav_nav_lcm::rolloutChannel(params_.lcm_channel_prefix));
    status_pub_ = std::make_unique<uav_nav_lcm::SealedPublisher>(
        stream_lcm_.get(), lcm_key_, uav_nav_lcm::statusChannel(params_.lcm_channel_prefix));
    const int64_t run_id = uav_nav_lcm::newRunId();
    stream_ = std::make_unique<ExperienceStream>(
        params_.producer_id, run_id, [this](const uavnav::rollout_chunk& c, int64_t session) {
          chunk_pub_->setSession(session);
          chunk_pub_->publish(c);
        }, uav_nav_lcm::statusSink(status_pub_.get()));
    if (model.announced) {
      stream_->onPolicyAdopted(*model.announced, lstm);
      requested_ = std::make_pair(model.announced->session_id, model.announced->version);
    }
    follower_->start([this](const uav_nav_lcm::AnnounceInfo& info) { onAnnounceReceived(info); });
    ROS_INFO("policy_node: streaming as producer %lld (run %lld): chunks on %s, announces on %s, "
             "LCM %s; the answer waits whenever the announced step quota is used up",
             static_cast<long long>(params_.producer_id), static_cast<long long>(run_id),
             uav_nav_lcm::rolloutChannel(params_.lcm_channel_prefix).c_str(),
             uav_nav_lcm::policyChannel(params_.lcm_channel_prefix).c_str(), params_.lcm_url.c_str());
  }
  reload_spinner_.start();

  ROS_INFO("policy_node: %s from %s, mode %s, %s, frames %s -> %s, sensor timeout %.2f s, goal %s",
           describe(model).c_str(), model.path.c_str(), modeName(params_.mode),
           enabled_ ? "enabled" : "disabled until ~enable", odom_frame_.c_str(),
           base_stabilized_frame_.c_str(), params_.sensor_timeout_s,
           params_.goal_map_m ? "from ~goal (used without an episode topic)" : "from the episode topic");
}

PolicyRos::~PolicyRos() {
  // Nothing may post to the queues once this object goes: the follower first, then the
  // reload thread (its loads post wake-ups), then what is still queued.
  if (follower_) follower_->stop();
  // The reload queue must stop before the service and timer that post to it go away.
  reload_spinner_.stop();
  reload_srv_.shutdown();
  collect_timer_.stop();
  const uint64_t owner = reinterpret_cast<uint64_t>(this);
  reload_queue_.removeByID(owner);
  ros::getGlobalCallbackQueue()->removeByID(owner);
  if (stream_) {
    stream_->flush();
    const StreamCounters& s = stream_->counters();
    ROS_INFO("policy_node: streamed %llu steps in %llu chunks (%llu publish failures), %llu "
             "episodes, %llu breaks, %llu withheld scans, %llu versions",
             static_cast<unsigned long long>(s.steps), static_cast<unsigned long long>(s.chunks),
             static_cast<unsigned long long>(chunk_pub_->failures()),
             static_cast<unsigned long long>(s.episodes), static_cast<unsigned long long>(s.breaks),
             static_cast<unsigned long long>(counters_.withheld_scans),
             static_cast<unsigned long long>(s.adoptions));
  }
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
  // The same stamp again is the simulator republishing a scan that waits for its partners.
  if (pending_scan_ && pending_scan_->header.stamp != msg->header.stamp) {
    // A newer scan came before the older one's odometry or episode message: answer it now.
    ++counters_.unsynced_scans;
    answerScan(pending_scan_, true);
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
  // A streamed step needs its episode message (the simulator republishes until answered).
  if (stream_ && !episodes_seen_) return;
  if (episodes_seen_) {
    const auto& newest = episodes_[(episode_next_ + episodes_.size() - 1) % episodes_.size()];
    if (newest->header.stamp < stamp) return;
  }
  sensor_msgs::LaserScan::ConstPtr scan = std::move(pending_scan_);
  pending_scan_.reset();
  answerScan(std::move(scan), false);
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

const uav_nav_msgs::EpisodeStep* PolicyRos::exactEpisode(const ros::Time& stamp) const {
  for (const auto& m : episodes_) {
    if (m && m->header.stamp == stamp) return m.get();
  }
  return nullptr;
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
  const LoadedPolicy& model = *swap_.current();
  const ModelConfig& c = model.policy.config();
  active_version_ = c.policy_version;
  memory_rule_.setTMax(c.t_max);
  // The new weights continue the episode's memory (LSTM state kept, attention rebuilt from the
  // last observations), so a streamed chunk after the swap still says where the memory began;
  // only a model whose memory layout differs starts afresh.
  const bool kept = swap_.keptMemory();
  if (!kept) {
    ++counters_.memory_resets;
    memory_rule_.memoryReset();
  }
  const auto lstm = static_cast<size_t>(c.lstmStateSize());
  record_.lstm_h_before.resize(lstm);
  record_.lstm_c_before.resize(lstm);
  if (stream_ && model.announced) stream_->onPolicyAdopted(*model.announced, static_cast<int>(lstm));
  ROS_INFO("policy_node: now flying %s from %s (%s)", describe(model).c_str(), model.path.c_str(),
           kept ? "memory carried over" : "memory reset: its memory layout differs");
}

void PolicyRos::resetMemory() {
  swap_.current()->reset();
  memory_rule_.memoryReset();
  ++counters_.memory_resets;
}

void PolicyRos::answerScan(sensor_msgs::LaserScan::ConstPtr scan_ptr, bool unsynced) {
  const sensor_msgs::LaserScan& scan = *scan_ptr;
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
  Eigen::Vector3d goal_map;
  const std::optional<EpisodeInfo> episode = episodeFor(stamp, &goal_map);
  const bool terminal = episode && episode->done;
  if (stream_ && stamp != last_joined_stamp_) {
    last_joined_stamp_ = stamp;
    joinOutcome(stamp);
  }
  // Streaming, a terminal observation is answered by the version whose steps led to it (its
  // value bootstraps them); a new version takes over at the next episode's first step.
  if (!(stream_ && terminal)) adoptPendingModel();
  std::string why;
  if (sensorsSilent(ros::Time::now(), &why)) return;  // the watchdog sends zeros
  if (silent_) {
    silent_ = false;
    resetMemory();  // the memory's steps are 50 ms apart; a silence breaks that
    ROS_INFO("policy_node: sensors back; memory reset");
  }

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

  if (stream_ && !terminal && !stream_->mayAct()) {
    // The version's quota is used up: no answer, so the lockstep simulator waits until the
    // next version (onStreamWake answers this scan then).
    if (!withheld_scan_ || withheld_scan_->header.stamp != stamp) ++counters_.withheld_scans;
    withheld_scan_ = std::move(scan_ptr);
    return;
  }
  withheld_scan_.reset();

  LoadedPolicy& model = *swap_.current();
  Policy& policy = model.policy;
  const ModelConfig& config = policy.config();
  // A streamed step that cannot continue its chunk's episode starts one, with fresh memory.
  const bool reset = memory_rule_.needsReset(episode, policy.stepIndex()) ||
                     (stream_ && episode && !terminal && stream_->needsMemoryReset(*episode));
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
  const bool finite_output =
      allFinite(record_.u) && allFinite(out.log_std) && std::isfinite(out.value);
  if (stream_) {
    if (terminal) {
      stream_->terminalValue(out.value);
    } else if (finite_output) {
      stream_->acted(record_);
    }
  }

  if (!finite_output) {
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
  if (record_latency_) recordLatency();
}

void PolicyRos::joinOutcome(const ros::Time& stamp) {
  const uav_nav_msgs::EpisodeStep* msg = exactEpisode(stamp);
  StepOutcome outcome = msg ? outcomeOf(*msg) : StepOutcome{};
  if (odom_) {
    const Vector3& p = odom_->vehicle.position_m;
    outcome.position_m = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
  }
  if (stream_->observe(msg ? &outcome : nullptr) == ExperienceStream::Joined::kBroken &&
      gap_throttle_.ready()) {
    ROS_WARN("policy_node: the outcome of the last streamed step did not come with the "
             "observation at %.3f; its episode is abandoned (%llu breaks so far)", stamp.toSec(),
             static_cast<unsigned long long>(stream_->counters().breaks));
  }
}

void PolicyRos::postToControl(std::function<void()> f) {
  ros::getGlobalCallbackQueue()->addCallback(boost::make_shared<FunctionCallback>(std::move(f)),
                                             reinterpret_cast<uint64_t>(this));
}

void PolicyRos::onStreamWake() {
  if (const auto info = follower_->latest()) stream_->onAnnounce(*info);
  if (!withheld_scan_) return;  // the next scan adopts a new version
  record_latency_ = false;
  answerScan(withheld_scan_, false);
  record_latency_ = true;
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
  if (stream_) stream_->reportStatus();  // repeats the quota-used status while it waits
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
  char msg[200];
  std::snprintf(msg, sizeof(msg), "%s, %s, version %llu%s%s%s%s", modeName(params_.mode),
                enabled_ ? "enabled" : "disabled", static_cast<unsigned long long>(c.policy_version),
                withheld_scan_ ? ", step quota used: waiting for the trainer's next version" : "",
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
  addValue(status, "stream", stream_ ? "true" : "false");
  if (stream_) {
    const StreamCounters& sc = stream_->counters();
    const uav_nav_lcm::AnnounceCounters ac = follower_->counters();
    addNumber(status, "producer_id", params_.producer_id);
    addNumber(status, "stream_version", stream_->hasPolicy() ? stream_->version() : -1);
    addNumber(status, "quota_remaining", stream_->quotaRemaining());
    addValue(status, "withholding", withheld_scan_ ? "true" : "false");
    addNumber(status, "withheld_scans", counters_.withheld_scans);
    addNumber(status, "stream_steps", sc.steps);
    addNumber(status, "stream_chunks", sc.chunks);
    addNumber(status, "chunk_publish_failures", chunk_pub_->failures());
    addNumber(status, "stream_episodes", sc.episodes);
    addNumber(status, "stream_breaks", sc.breaks);
    addNumber(status, "stream_adoptions", sc.adoptions);
    addNumber(status, "stream_statuses", stream_->statusesSent());
    addNumber(status, "announces_accepted", ac.accepted);
    addNumber(status, "announces_bad_tag", ac.bad_tag);
    addNumber(status, "announces_decode_failures", ac.decode_failures);
    addNumber(status, "announced_loads_ok", announced_loads_ok_.load());
    addNumber(status, "announced_loads_refused", announced_loads_refused_.load());
  }

  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  array.status.push_back(std::move(status));
  diagnostics_pub_.publish(array);
}

// ---- ~reload_weights thread ---------------------------------------------------------------------

bool PolicyRos::onReloadWeights(uav_nav_msgs::ReloadWeights::Request& req,
                                uav_nav_msgs::ReloadWeights::Response& res) {
  if (stream_) {
    // Chunks must carry the version the trainer announced; a file from elsewhere would not be.
    res.success = false;
    res.version = static_cast<uint32_t>(active_version_.load());
    res.message = "refused " + req.path + ": streaming (~stream), weights follow the trainer's "
                  "announces; still flying version " + std::to_string(res.version);
    ++reloads_failed_;
    ROS_WARN("policy_node: reload_weights %s", res.message.c_str());
    return true;
  }
  try {
    std::unique_ptr<LoadedPolicy> next = loadPolicy(req.path);  // every check, replay included
    const uint64_t version = next->policy.config().policy_version;
    res.message = "accepted " + describe(*next) + "; flying it from the next scan (memory carried over if its layout matches)";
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

std::unique_ptr<LoadedPolicy> PolicyRos::loadAnnounced(const uav_nav_lcm::AnnounceInfo& info) {
  auto model = std::make_unique<LoadedPolicy>(loadAnnouncedWeights(info, stream_lstm_dim_), info.path);
  const ModelConfig& c = model->policy.config();
  if (stream_lstm_dim_ < 0) stream_lstm_dim_ = c.lstmStateSize();
  model->announced = AnnouncedVersion{info.session_id, info.version, info.quota};
  return model;
}

void PolicyRos::onAnnouncedLoad(const uav_nav_lcm::AnnounceInfo& info) {
  try {
    std::unique_ptr<LoadedPolicy> next = loadAnnounced(info);
    ROS_INFO("policy_node: announced %s verified; flying it from the next step",
             describe(*next).c_str());
    if (info.goal_radius_m > 0.0) {
      // The goal is judged by the simulator node, which this node cannot reconfigure.
      ROS_WARN_ONCE("policy_node: the trainer runs a curriculum (stage %d, goal radius %.2f m); the ROS "
                    "training path flies the simulator's own task, so train the curriculum on the fast path",
                    info.curriculum_stage, info.goal_radius_m);
    }
    swap_.offer(std::move(next));
    ++announced_loads_ok_;
  } catch (const std::exception& e) {
    ++announced_loads_refused_;
    ROS_WARN("policy_node: announced version %d refused: %s; retried at its next announce",
             info.version, e.what());
    std::lock_guard<std::mutex> lock(request_mutex_);
    if (requested_ == std::make_pair(info.session_id, info.version)) requested_.reset();
    return;
  }
  postToControl([this] { onStreamWake(); });
}

// ---- construction -------------------------------------------------------------------------------

std::unique_ptr<uav_nav_lcm::AnnounceFollower> PolicyRos::makeFollower() const {
  if (!params_.stream) return nullptr;
  return std::make_unique<uav_nav_lcm::AnnounceFollower>(
      params_.lcm_url, lcm_key_, uav_nav_lcm::policyChannel(params_.lcm_channel_prefix), params_.producer_id);
}

std::unique_ptr<LoadedPolicy> PolicyRos::initialModel() {
  if (!params_.weights.empty()) return loadPolicy(params_.weights);
  const std::string channel = uav_nav_lcm::policyChannel(params_.lcm_channel_prefix);
  ROS_INFO("policy_node: waiting for the trainer's first announce on %s (LCM %s)", channel.c_str(),
           params_.lcm_url.c_str());
  while (ros::ok()) {
    const std::optional<uav_nav_lcm::AnnounceInfo> info = follower_->waitForAnnounce(5.0);
    if (!info) {
      ROS_INFO("policy_node: still waiting for an announce on %s", channel.c_str());
      continue;
    }
    try {
      std::unique_ptr<LoadedPolicy> model = loadAnnounced(*info);
      return model;
    } catch (const std::exception& e) {
      ROS_WARN("policy_node: announced version %d refused: %s; waiting for the next announce",
               info->version, e.what());
    }
  }
  throw std::runtime_error("shut down while waiting for the trainer's first announce");
}

// ---- AnnounceFollower thread --------------------------------------------------------------------

void PolicyRos::onAnnounceReceived(const uav_nav_lcm::AnnounceInfo& info) {
  {
    std::lock_guard<std::mutex> lock(request_mutex_);
    const auto key = std::make_pair(info.session_id, info.version);
    if (requested_ != key) {
      requested_ = key;
      // Loading (file read, SHA-256, every loader check) runs on the reload thread, the
      // ModelSwap's one loading thread.
      reload_queue_.addCallback(
          boost::make_shared<FunctionCallback>([this, info] { onAnnouncedLoad(info); }),
          reinterpret_cast<uint64_t>(this));
    }
  }
  postToControl([this] { onStreamWake(); });  // a repeated announce may raise the quota
}

}  // namespace node
}  // namespace dual_memory_policy
