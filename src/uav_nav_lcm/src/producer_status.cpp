#include "uav_nav_lcm/producer_status.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace uav_nav_lcm {

QuotaWait quotaWait(const QuotaGate& gate, int64_t last_sequence) {
  QuotaWait w;
  w.session_id = gate.sessionId();
  w.version = gate.version();
  w.quota = static_cast<int32_t>(std::min<int64_t>(gate.quota(), std::numeric_limits<int32_t>::max()));
  w.steps = gate.used();
  w.last_sequence = last_sequence;
  return w;
}

StatusReporter::StatusReporter(int64_t producer_id, int64_t run_id, Sink sink, double period_s)
    : producer_id_(producer_id),
      run_id_(run_id),
      sink_(std::move(sink)),
      period_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s))) {
  if (!sink_) throw std::invalid_argument("StatusReporter: empty sink");
  if (!(period_s > 0.0)) throw std::invalid_argument("StatusReporter: period_s must be > 0");
}

void StatusReporter::waiting(const QuotaWait& wait, Clock::time_point now) {
  if (last_ && *last_ == wait && now - last_sent_ < period_) return;
  uavnav::producer_status msg;
  msg.schema_version = kSchemaVersion;
  msg.producer_id = producer_id_;
  msg.run_id = run_id_;
  msg.policy_version = wait.version;
  msg.quota = wait.quota;
  msg.steps = wait.steps;
  msg.last_sequence = wait.last_sequence;
  sink_(msg, wait.session_id);
  last_ = wait;
  last_sent_ = now;
  ++sent_;
}

StatusReporter::Sink statusSink(SealedPublisher* out) {
  if (out == nullptr) throw std::invalid_argument("statusSink: null SealedPublisher");
  return [out](const uavnav::producer_status& msg, int64_t session_id) {
    out->publish(session_id, encodeMessage(msg));
  };
}

}  // namespace uav_nav_lcm
