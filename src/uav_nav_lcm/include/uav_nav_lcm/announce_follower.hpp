// A producer's receiver of the trainer's announces on its own LCM instance: AnnounceReceiver
// (verify, decode, keep the newest) driven either on the caller's thread until the first announce
// or on a receive thread of its own that calls back for every accepted one.
//
// Threads: waitForAnnounce() before start(); the callback runs on the receive thread; latest() and
// counters() may be called from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "uav_nav_lcm/announce_receiver.hpp"

namespace uav_nav_lcm {

class AnnounceFollower {
 public:
  using Callback = std::function<void(const AnnounceInfo&)>;

  // Throws std::runtime_error if LCM cannot open url.
  AnnounceFollower(const std::string& url, Key key, const std::string& channel, int64_t producer_id);
  ~AnnounceFollower();
  AnnounceFollower(const AnnounceFollower&) = delete;
  AnnounceFollower& operator=(const AnnounceFollower&) = delete;

  // Handles messages on the calling thread until an announce is accepted or timeout_s passes.
  std::optional<AnnounceInfo> waitForAnnounce(double timeout_s);
  // Starts the receive thread; on_announce runs on it for every accepted announce.
  void start(Callback on_announce);
  void stop();

  std::optional<AnnounceInfo> latest() const { return receiver_.latest(); }
  AnnounceCounters counters() const { return receiver_.counters(); }

 private:
  void run(Callback on_announce);

  lcm::LCM lcm_;
  AnnounceReceiver receiver_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace uav_nav_lcm
