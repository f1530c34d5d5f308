// Producer side of the policy stream: verifies and decodes the trainer's policy_announce
// messages on <prefix>POLICY and keeps the newest one that concerns this producer, and the
// step quota rule of docs/lcm_protocol.md (QuotaGate).
//
// Threads: handle() and the lcm callback run on the thread that calls lcm::LCM::handle*();
// latest() and counters() may be called from any thread (a mutex guards the state).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "uav_nav_lcm/envelope.hpp"

namespace uav_nav_lcm {

struct AnnounceInfo {
  int64_t session_id = 0;  // sign this producer's chunks with it
  int32_t version = 0;
  Digest sha256{};  // of the whole weight file
  std::string path;
  int64_t training_step = 0;
  int32_t quota = 0;  // steps this producer may produce with this version
  int32_t blob_size = 0;
  int16_t blob_pieces = 0;
  int16_t curriculum_stage = 0;
  double goal_radius_m = 0.0;  // 0: the producer's own task; else in (0, kMaxGoalRadiusM]
  double mover_speed_mps = -1.0;  // < 0: the producer's own; else in [0, kMaxMoverSpeedMps]
  // The file's bytes when they came in policy_blob_piece messages (BlobAssembler: complete and
  // of the announced SHA-256); null: the producer reads `path`. Not part of the message.
  std::shared_ptr<const std::vector<uint8_t>> blob;
};

constexpr double kMaxGoalRadiusM = 5.0;
constexpr double kMaxMoverSpeedMps = 3.0;  // uav_sim::kMaxMoverSpeed_mps: faster cannot be escaped

struct AnnounceCounters {
  int64_t accepted = 0;  // verified, decoded and newer than or equal to the latest
  int64_t older = 0;  // verified but an older version of the current session
  int64_t bad_tag = 0;
  int64_t decode_failures = 0;
};

class AnnounceReceiver {
 public:
  AnnounceReceiver(Key key, std::string channel, int64_t producer_id);

  // Verifies and decodes one raw message received on the channel. Returns the announce as
  // it concerns this producer when it is accepted (a new session, a newer version, or the
  // same version again, e.g. with a larger quota), nullopt otherwise (*error says why).
  std::optional<AnnounceInfo> handle(const void* data, std::size_t size, std::string* error = nullptr);

  // Subscribes to the channel on lc; the callback calls handle().
  void subscribe(lcm::LCM* lc);

  std::optional<AnnounceInfo> latest() const;
  AnnounceCounters counters() const;

 private:
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);

  Key key_;
  std::string channel_;
  int64_t producer_id_;
  mutable std::mutex mutex_;
  std::optional<AnnounceInfo> latest_;
  AnnounceCounters counters_;
};

// The on-policy rule: a producer may take `quota` steps with a version, then waits for the
// next version. The quota of a version may grow with a repeated announce; a new version or a
// new session starts a fresh count. Not thread-safe: owned by the stepping thread.
class QuotaGate {
 public:
  // Returns true if the announce is a new policy (version or session changed): load it.
  bool onAnnounce(const AnnounceInfo& info);
  // Steps left with the current version (0 before any announce).
  int64_t remaining() const { return has_policy_ ? quota_ - used_ : 0; }
  void consume(int64_t steps) { used_ += steps; }
  int32_t version() const { return version_; }
  int64_t sessionId() const { return session_id_; }
  int64_t quota() const { return quota_; }
  int64_t used() const { return used_; }

 private:
  bool has_policy_ = false;
  int64_t session_id_ = 0;
  int32_t version_ = 0;
  int64_t quota_ = 0;
  int64_t used_ = 0;
};

}  // namespace uav_nav_lcm
