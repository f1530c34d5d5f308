#include "uav_nav_lcm/announce_receiver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <uavnav/policy_announce.hpp>

namespace uav_nav_lcm {

AnnounceReceiver::AnnounceReceiver(Key key, std::string channel, int64_t producer_id)
    : key_(std::move(key)), channel_(std::move(channel)), producer_id_(producer_id) {}

std::optional<AnnounceInfo> AnnounceReceiver::handle(const void* data, std::size_t size, std::string* error) {
  auto fail = [&](int64_t AnnounceCounters::*counter, const std::string& why) -> std::optional<AnnounceInfo> {
    std::lock_guard<std::mutex> lock(mutex_);
    ++(counters_.*counter);
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  const OpenedEnvelope env = openEnvelope(key_, channel_, data, size);
  if (env.status == OpenStatus::kBadTag) return fail(&AnnounceCounters::bad_tag, env.error);
  if (env.status != OpenStatus::kOk) return fail(&AnnounceCounters::decode_failures, env.error);
  uavnav::policy_announce msg;
  int used = -1;
  try {
    used = msg.decode(env.payload.data(), 0, static_cast<int>(env.payload.size()));
  } catch (const std::exception& e) {  // lengths inside a signed payload are trusted, but check
    return fail(&AnnounceCounters::decode_failures, std::string("policy_announce: ") + e.what());
  }
  if (used < 0 || static_cast<std::size_t>(used) != env.payload.size()) {
    return fail(&AnnounceCounters::decode_failures, "policy_announce does not decode");
  }
  if (msg.schema_version != kSchemaVersion || msg.n_quotas < 0 ||
      msg.producer_ids.size() != static_cast<std::size_t>(msg.n_quotas) ||
      msg.step_quotas.size() != static_cast<std::size_t>(msg.n_quotas)) {
    return fail(&AnnounceCounters::decode_failures, "policy_announce: bad schema or quota lists");
  }
  if (msg.curriculum_stage < 0 || !std::isfinite(msg.goal_radius_m) || msg.goal_radius_m < 0.0 ||
      msg.goal_radius_m > kMaxGoalRadiusM) {
    return fail(&AnnounceCounters::decode_failures,
                "policy_announce: curriculum stage " + std::to_string(msg.curriculum_stage) + " with goal radius " +
                    std::to_string(msg.goal_radius_m) + " m is out of range (stage >= 0, radius 0 or (0, " +
                    std::to_string(kMaxGoalRadiusM) + "] m)");
  }
  if (!std::isfinite(msg.mover_speed_mps) || msg.mover_speed_mps > kMaxMoverSpeedMps) {
    return fail(&AnnounceCounters::decode_failures,
                "policy_announce: curriculum mover speed " + std::to_string(msg.mover_speed_mps) +
                    " m/s is out of range (negative for the producer's own, or [0, " +
                    std::to_string(kMaxMoverSpeedMps) + "] m/s)");
  }
  AnnounceInfo info;
  info.session_id = env.session_id;
  info.version = msg.version;
  std::copy(msg.sha256, msg.sha256 + 32, info.sha256.begin());
  info.path = msg.path;
  info.training_step = msg.training_step;
  info.quota = msg.default_quota;
  for (int i = 0; i < msg.n_quotas; ++i) {
    if (msg.producer_ids[static_cast<std::size_t>(i)] == producer_id_) {
      info.quota = msg.step_quotas[static_cast<std::size_t>(i)];
    }
  }
  info.blob_size = msg.blob_size;
  info.blob_pieces = msg.blob_pieces;
  info.curriculum_stage = msg.curriculum_stage;
  info.goal_radius_m = msg.goal_radius_m;
  info.mover_speed_mps = msg.mover_speed_mps;
  std::lock_guard<std::mutex> lock(mutex_);
  if (latest_ && latest_->session_id == info.session_id && info.version < latest_->version) {
    ++counters_.older;
    if (error != nullptr) *error = "older version " + std::to_string(info.version);
    return std::nullopt;
  }
  ++counters_.accepted;
  latest_ = info;
  return info;
}

void AnnounceReceiver::subscribe(lcm::LCM* lc) {
  if (lc == nullptr) throw std::invalid_argument("AnnounceReceiver::subscribe: null lcm::LCM");
  lc->subscribe(channel_, &AnnounceReceiver::onMessage, this);
}

void AnnounceReceiver::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  if (channel != channel_) return;
  handle(rbuf->data, rbuf->data_size);
}

std::optional<AnnounceInfo> AnnounceReceiver::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

AnnounceCounters AnnounceReceiver::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

bool QuotaGate::onAnnounce(const AnnounceInfo& info) {
  const bool fresh = !has_policy_ || info.session_id != session_id_ || info.version != version_;
  if (fresh) {
    has_policy_ = true;
    session_id_ = info.session_id;
    version_ = info.version;
    used_ = 0;
    quota_ = info.quota;
  } else {
    quota_ = std::max<int64_t>(quota_, info.quota);
  }
  return fresh;
}

}  // namespace uav_nav_lcm
