// ~stream (docs/training_ros.md): the policy node's LCM side as a training producer. An
// AnnounceFollower thread receives the trainer's announces; each new version is loaded and
// verified on the node's reload thread and offered through the node's ModelSwap; both post a
// wake-up onto the control thread, which streams its experience through stream() and withholds
// its answer while the version's step quota is used up.
//
// Threads: onAnnounce on the follower's, loads on the reload queue's, the rest on the control
// thread (the global callback queue).
#pragma once

#include "diagnostic_fields.hpp"
#include "experience_streamer.hpp"
#include "loaded_policy.hpp"
#include "policy_params.hpp"
#include "scan_sync.hpp"

#include "dual_memory_policy/policy_swap.hpp"
#include "uav_nav_lcm/announce_follower.hpp"

#include <ros/callback_queue.h>
#include <ros/time.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

namespace dual_memory_policy {
namespace node {

class StreamProducer {
 public:
  // Reads the key and opens the announce channel; nothing runs yet.
  explicit StreamProducer(const PolicyNodeParams& params);
  // The file of the trainer's first announce that loads; waits for it. Throws
  // std::runtime_error if ROS shuts down first.
  std::unique_ptr<LoadedPolicy> firstModel();
  // Streams from now on, `flying` being the model in `swap`. Announced versions are loaded on
  // reload_queue's thread and offered to `swap`; `wake` is posted onto the control thread after
  // each announce and each load. Callbacks are queued under `owner` (removeByID on shutdown).
  // Throws std::runtime_error if LCM cannot be opened.
  void start(const LoadedPolicy& flying, ModelSwap<LoadedPolicy>* swap,
             ros::CallbackQueue* reload_queue, uint64_t owner, std::function<void()> wake);
  // Stops the follower thread: no announce is posted after this.
  void stopFollowing() { follower_.stop(); }

  // ---- control thread ----
  ExperienceStream& stream() { return *stream_; }
  // A repeated announce of the flying version may raise its quota.
  void onWake();
  // The outcome of the step waiting for the observation stamped `stamp`: `msg`, its episode
  // message (nullptr if none), at the vehicle's position.
  void joinOutcome(const ros::Time& stamp, const EpisodeMessage* msg,
                   const std::optional<VehicleView>& vehicle);
  // The stream's /diagnostics values; withholding and withheld_scans are the node's.
  void addFields(DiagnosticFields& f, bool withholding, uint64_t withheld_scans) const;

 private:
  void onAnnounce(const uav_nav_lcm::AnnounceInfo& info);  // follower thread
  void load(const uav_nav_lcm::AnnounceInfo& info);        // reload thread
  void post(ros::CallbackQueueInterface* queue, std::function<void()> f);

  const PolicyNodeParams& params_;
  uav_nav_lcm::Key key_;
  uav_nav_lcm::AnnounceFollower follower_;
  int lstm_dim_ = -1;  // fixed by the first announced model; constructor, then reload thread
  ModelSwap<LoadedPolicy>* swap_ = nullptr;
  ros::CallbackQueue* reload_queue_ = nullptr;
  uint64_t owner_ = 0;
  std::function<void()> wake_;

  std::unique_ptr<lcm::LCM> lcm_;  // publishing only (the follower has its own)
  std::unique_ptr<uav_nav_lcm::LcmChunkPublisher> chunk_pub_;
  std::unique_ptr<uav_nav_lcm::SealedPublisher> status_pub_;
  std::unique_ptr<ExperienceStream> stream_;
  WallThrottle break_throttle_{5.0};
  // follower and reload threads: the (session, version) being loaded or loaded
  std::mutex request_mutex_;
  std::optional<std::pair<int64_t, int32_t>> requested_;
  std::atomic<uint64_t> loads_ok_{0}, loads_refused_{0};
};

}  // namespace node
}  // namespace dual_memory_policy
