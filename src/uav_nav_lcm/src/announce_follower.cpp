#include "uav_nav_lcm/announce_follower.hpp"

#include <chrono>
#include <stdexcept>

namespace uav_nav_lcm {

AnnounceFollower::AnnounceFollower(const std::string& url, Key key, const std::string& channel,
                                   int64_t producer_id)
    : lcm_(url), receiver_(std::move(key), channel, producer_id) {
  if (!lcm_.good()) throw std::runtime_error("cannot open LCM " + url);
  receiver_.subscribe(&lcm_);
}

AnnounceFollower::~AnnounceFollower() { stop(); }

std::optional<AnnounceInfo> AnnounceFollower::waitForAnnounce(double timeout_s) {
  const int64_t before = receiver_.counters().accepted;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (receiver_.counters().accepted == before && std::chrono::steady_clock::now() < deadline) {
    lcm_.handleTimeout(50);
  }
  if (receiver_.counters().accepted == before) return std::nullopt;
  return receiver_.latest();
}

void AnnounceFollower::start(Callback on_announce) {
  if (thread_.joinable()) throw std::logic_error("AnnounceFollower already started");
  stop_ = false;
  thread_ = std::thread(&AnnounceFollower::run, this, std::move(on_announce));
}

void AnnounceFollower::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void AnnounceFollower::run(Callback on_announce) {
  int64_t seen = receiver_.counters().accepted;
  while (!stop_) {
    // The timeout bounds how long stop() waits.
    if (lcm_.handleTimeout(100) <= 0) continue;
    const int64_t accepted = receiver_.counters().accepted;
    if (accepted == seen) continue;
    seen = accepted;
    if (const auto info = receiver_.latest()) on_announce(*info);
  }
}

}  // namespace uav_nav_lcm
