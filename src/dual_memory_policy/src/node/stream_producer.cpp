#include "stream_producer.hpp"

#include <ros/callback_queue_interface.h>
#include <ros/console.h>
#include <ros/init.h>

#include <boost/make_shared.hpp>

#include <stdexcept>
#include <string>

namespace dual_memory_policy {
namespace node {
namespace {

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

}  // namespace

StreamProducer::StreamProducer(const PolicyNodeParams& params)
    : params_(params),
      key_(uav_nav_lcm::readKeyFile(params.lcm_key_file)),
      follower_(params.lcm_url, key_, uav_nav_lcm::policyChannel(params.lcm_channel_prefix),
                params.producer_id) {}

std::unique_ptr<LoadedPolicy> StreamProducer::firstModel() {
  const std::string channel = uav_nav_lcm::policyChannel(params_.lcm_channel_prefix);
  ROS_INFO("policy_node: waiting for the trainer's first announce on %s (LCM %s)", channel.c_str(),
           params_.lcm_url.c_str());
  while (ros::ok()) {
    const std::optional<uav_nav_lcm::AnnounceInfo> info = follower_.waitForAnnounce(5.0);
    if (!info) {
      ROS_INFO("policy_node: still waiting for an announce on %s", channel.c_str());
      continue;
    }
    try {
      return loadAnnounced(*info, &lstm_dim_);
    } catch (const std::exception& e) {
      ROS_WARN("policy_node: announced version %d refused: %s; waiting for the next announce",
               info->version, e.what());
    }
  }
  throw std::runtime_error("shut down while waiting for the trainer's first announce");
}

void StreamProducer::start(const LoadedPolicy& flying, ModelSwap<LoadedPolicy>* swap,
                           ros::CallbackQueue* reload_queue, uint64_t owner,
                           std::function<void()> wake) {
  swap_ = swap;
  reload_queue_ = reload_queue;
  owner_ = owner;
  wake_ = std::move(wake);
  lcm_ = std::make_unique<lcm::LCM>(params_.lcm_url);
  if (!lcm_->good()) throw std::runtime_error("cannot open LCM " + params_.lcm_url);
  chunk_pub_ = std::make_unique<uav_nav_lcm::LcmChunkPublisher>(
      lcm_.get(), key_, uav_nav_lcm::rolloutChannel(params_.lcm_channel_prefix));
  status_pub_ = std::make_unique<uav_nav_lcm::SealedPublisher>(
      lcm_.get(), key_, uav_nav_lcm::statusChannel(params_.lcm_channel_prefix));
  const int64_t run_id = uav_nav_lcm::newRunId();
  stream_ = std::make_unique<ExperienceStream>(
      params_.producer_id, run_id, [this](const uavnav::rollout_chunk& c, int64_t session) {
        chunk_pub_->setSession(session);
        chunk_pub_->publish(c);
      }, uav_nav_lcm::statusSink(status_pub_.get()));
  if (flying.announced) {
    stream_->onPolicyAdopted(*flying.announced, flying.policy.config().lstmStateSize());
    requested_ = std::make_pair(flying.announced->session_id, flying.announced->version);
  }
  follower_.start([this](const uav_nav_lcm::AnnounceInfo& info) { onAnnounce(info); });
  ROS_INFO("policy_node: streaming as producer %lld (run %lld): chunks on %s, announces on %s, "
           "LCM %s; the answer waits whenever the announced step quota is used up",
           static_cast<long long>(params_.producer_id), static_cast<long long>(run_id),
           uav_nav_lcm::rolloutChannel(params_.lcm_channel_prefix).c_str(),
           uav_nav_lcm::policyChannel(params_.lcm_channel_prefix).c_str(), params_.lcm_url.c_str());
}

void StreamProducer::onWake() {
  if (const auto info = follower_.latest()) stream_->onAnnounce(*info);
}

void StreamProducer::joinOutcome(const ros::Time& stamp, const EpisodeMessage* msg,
                                 const std::optional<VehicleView>& vehicle) {
  StepOutcome outcome = msg ? msg->outcome : StepOutcome{};
  if (vehicle) {
    const Vector3& p = vehicle->position_m;
    outcome.position_m = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
  }
  if (stream_->observe(msg ? &outcome : nullptr) == ExperienceStream::Joined::kBroken &&
      break_throttle_.ready()) {
    ROS_WARN("policy_node: the outcome of the last streamed step did not come with the "
             "observation at %.3f; its episode is abandoned (%llu breaks so far)", stamp.toSec(),
             static_cast<unsigned long long>(stream_->counters().breaks));
  }
}

void StreamProducer::addFields(DiagnosticFields& f, bool withholding,
                               uint64_t withheld_scans) const {
  const StreamCounters& sc = stream_->counters();
  const uav_nav_lcm::AnnounceCounters ac = follower_.counters();
  f.number("producer_id", params_.producer_id);
  f.number("stream_version", stream_->hasPolicy() ? stream_->version() : -1);
  f.number("quota_remaining", stream_->quotaRemaining());
  f.flag("withholding", withholding);
  f.counter("withheld_scans", withheld_scans);
  f.counter("stream_steps", sc.steps);
  f.counter("stream_chunks", sc.chunks);
  f.counter("chunk_publish_failures", chunk_pub_->failures());
  f.counter("stream_episodes", sc.episodes);
  f.counter("stream_breaks", sc.breaks);
  f.counter("stream_adoptions", sc.adoptions);
  f.counter("stream_statuses", stream_->statusesSent());
  f.counter("announces_accepted", ac.accepted);
  f.counter("announces_bad_tag", ac.bad_tag);
  f.counter("announces_decode_failures", ac.decode_failures);
  f.counter("announced_loads_ok", loads_ok_.load());
  f.counter("announced_loads_refused", loads_refused_.load());
}

void StreamProducer::onAnnounce(const uav_nav_lcm::AnnounceInfo& info) {
  {
    std::lock_guard<std::mutex> lock(request_mutex_);
    const auto key = std::make_pair(info.session_id, info.version);
    if (requested_ != key) {
      requested_ = key;
      // Loading (file read, SHA-256, every loader check) runs on the reload thread, the
      // ModelSwap's one loading thread.
      post(reload_queue_, [this, info] { load(info); });
    }
  }
  post(ros::getGlobalCallbackQueue(), wake_);  // a repeated announce may raise the quota
}

void StreamProducer::load(const uav_nav_lcm::AnnounceInfo& info) {
  try {
    std::unique_ptr<LoadedPolicy> next = loadAnnounced(info, &lstm_dim_);
    ROS_INFO("policy_node: announced %s verified; flying it from the next step",
             describe(*next).c_str());
    if (info.goal_radius_m > 0.0 || info.mover_speed_mps >= 0.0) {
      // The goal and the movers belong to the simulator node, which this node cannot reconfigure.
      ROS_WARN_ONCE("policy_node: the trainer runs a curriculum (stage %d, goal radius %.2f m, mover speed "
                    "%.2f m/s; 0 and negative: the simulator's own); the ROS training path flies the "
                    "simulator's own task, so train the curriculum on the fast path",
                    info.curriculum_stage, info.goal_radius_m, info.mover_speed_mps);
    }
    swap_->offer(std::move(next));
    ++loads_ok_;
  } catch (const std::exception& e) {
    ++loads_refused_;
    ROS_WARN("policy_node: announced version %d refused: %s; retried at its next announce",
             info.version, e.what());
    std::lock_guard<std::mutex> lock(request_mutex_);
    if (requested_ == std::make_pair(info.session_id, info.version)) requested_.reset();
    return;
  }
  post(ros::getGlobalCallbackQueue(), wake_);
}

void StreamProducer::post(ros::CallbackQueueInterface* queue, std::function<void()> f) {
  queue->addCallback(boost::make_shared<FunctionCallback>(std::move(f)), owner_);
}

}  // namespace node
}  // namespace dual_memory_policy
