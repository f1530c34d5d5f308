// Producer side of the liveness rule (DESIGN 4.7, docs/lcm_protocol.md "Liveness"): a producer
// that has used its step quota says so in a uavnav::producer_status message on <prefix>STATUS,
// at once and then every period while it waits. Chunks get lost (UDP), so the trainer cannot
// tell a waiting producer from a slow one by what it received; the status tells it, and it tops
// the quota up when its batch is short. Lost statuses are covered by the repeats (and, in the
// end, by the trainer's stall timeout).
//
// Not thread-safe: owned by the producer's stepping thread (its sink may publish from there).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>

#include <uavnav/producer_status.hpp>

#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/sealed_publisher.hpp"

namespace uav_nav_lcm {

constexpr double kDefaultStatusPeriod_s = 0.5;

// What a waiting producer reports: the version whose quota is used up, signed with its session.
struct QuotaWait {
  int64_t session_id = 0;
  int32_t version = 0;
  int32_t quota = 0;          // the largest quota announced for the version
  int64_t steps = 0;          // steps produced with the version, all of them sent
  int64_t last_sequence = -1; // of the last chunk sent in this run, -1 before the first

  bool operator==(const QuotaWait& o) const {
    return session_id == o.session_id && version == o.version && quota == o.quota && steps == o.steps &&
           last_sequence == o.last_sequence;
  }
  bool operator!=(const QuotaWait& o) const { return !(*this == o); }
};

// The wait of a producer whose gate's quota is used up; last_sequence: of its last chunk sent.
QuotaWait quotaWait(const QuotaGate& gate, int64_t last_sequence);

class StatusReporter {
 public:
  using Clock = std::chrono::steady_clock;
  using Sink = std::function<void(const uavnav::producer_status&, int64_t session_id)>;

  // Throws std::invalid_argument for an empty sink or a period <= 0.
  StatusReporter(int64_t producer_id, int64_t run_id, Sink sink, double period_s = kDefaultStatusPeriod_s);

  // The producer waits in `wait`: sends it now if it differs from the last one sent (or the
  // producer stepped since), else once period_s has passed since the last send.
  void waiting(const QuotaWait& wait, Clock::time_point now = Clock::now());
  // The producer steps again: nothing is sent until it waits again.
  void stepping() { last_.reset(); }

  int64_t sent() const { return sent_; }

 private:
  int64_t producer_id_, run_id_;
  Sink sink_;
  Clock::duration period_;
  std::optional<QuotaWait> last_;  // sent, and the producer has waited since
  Clock::time_point last_sent_{};
  int64_t sent_ = 0;
};

// The sink that seals each status for its session and publishes it (on out's channel).
StatusReporter::Sink statusSink(SealedPublisher* out);

}  // namespace uav_nav_lcm
