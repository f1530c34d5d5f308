// Publishes the LCM messages of one channel sealed in signed envelopes (docs/lcm_protocol.md):
// what every producer-side sender (chunks, statuses) shares.
//
// Threads: publish() may be called from any thread (lcm::LCM::publish is thread-safe; the
// counters are atomic).
#pragma once

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "uav_nav_lcm/envelope.hpp"

namespace uav_nav_lcm {

// The LCM encoding of a generated message (fingerprint included), as sealed into an envelope.
template <class Message>
std::vector<uint8_t> encodeMessage(const Message& msg) {
  std::vector<uint8_t> out(static_cast<std::size_t>(msg.getEncodedSize()));
  if (msg.encode(out.data(), 0, static_cast<int>(out.size())) != static_cast<int>(out.size())) {
    throw std::runtime_error(std::string(Message::getTypeName()) + " encode failed");
  }
  return out;
}

class SealedPublisher {
 public:
  // Throws std::invalid_argument for a null lcm.
  SealedPublisher(lcm::LCM* lcm, Key key, std::string channel);
  // Seals payload for session_id and publishes it; returns whether LCM took it.
  bool publish(int64_t session_id, const std::vector<uint8_t>& payload);
  int64_t published() const { return published_.load(); }
  int64_t failures() const { return failures_.load(); }

 private:
  lcm::LCM* lcm_;
  Key key_;
  std::string channel_;
  std::atomic<int64_t> published_{0};
  std::atomic<int64_t> failures_{0};
};

}  // namespace uav_nav_lcm
