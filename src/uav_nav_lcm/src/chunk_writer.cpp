#include "uav_nav_lcm/chunk_writer.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>

namespace uav_nav_lcm {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "rollout_chunk.obs is little-endian float32: copy bytes only on a little-endian host");

int64_t newRunId() {
  const auto ns = std::chrono::system_clock::now().time_since_epoch();
  std::random_device rd;
  const uint64_t noise = (uint64_t{rd()} << 32) ^ rd();
  return static_cast<int64_t>(static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(ns).count()) ^ (noise >> 1));
}

ChunkWriter::ChunkWriter(const ChunkWriterConfig& config, Sink sink,
                         std::shared_ptr<SequenceCounter> sequence)
    : config_(config), sink_(std::move(sink)),
      sequence_(sequence ? std::move(sequence) : std::make_shared<SequenceCounter>()) {
  if (config_.obs_dim <= 0 || config_.obs_dim > 4096) throw std::invalid_argument("ChunkWriter: obs_dim out of range");
  if (config_.lstm_dim < 0 || config_.lstm_dim > 4096) throw std::invalid_argument("ChunkWriter: lstm_dim out of range");
  if (config_.steps_per_chunk < 1 || config_.steps_per_chunk > kMaxChunkSteps) {
    throw std::invalid_argument("ChunkWriter: steps_per_chunk must be 1.." + std::to_string(kMaxChunkSteps));
  }
  if (!sink_) throw std::invalid_argument("ChunkWriter: empty sink");
  const auto n = static_cast<std::size_t>(config_.steps_per_chunk);
  chunk_.obs.reserve(n * static_cast<std::size_t>(config_.obs_dim) * sizeof(float));
  chunk_.u.reserve(n);
  chunk_.reward_terms.reserve(n);
}

void ChunkWriter::beginEpisode(int64_t episode_id) {
  if (in_episode_ && ended_by_flag_) {
    throw std::logic_error("ChunkWriter: the last step ended the episode; call endEpisode before beginEpisode");
  }
  if (in_episode_ && held_ > 0) emit(std::numeric_limits<float>::quiet_NaN(), EndReason::kNone);
  in_episode_ = true;
  ended_by_flag_ = false;
  split_before_next_ = false;
  episode_id_ = episode_id;
  step_ = 0;
  memory_start_ = 0;
}

void ChunkWriter::addStep(const StepRecord& s) {
  if (!in_episode_) throw std::logic_error("ChunkWriter: addStep outside an episode (beginEpisode first)");
  if (ended_by_flag_) throw std::logic_error("ChunkWriter: addStep after a terminated/truncated step");
  if (s.obs == nullptr) throw std::invalid_argument("ChunkWriter: null obs");
  if (s.terminated && s.truncated) throw std::invalid_argument("ChunkWriter: a step cannot be both terminated and truncated");
  if (held_ > 0 && (held_ == config_.steps_per_chunk || split_before_next_ ||
                    s.policy_version != chunk_.policy_version)) {
    // This step's value is V(observation after the held chunk) only under the same weights.
    const bool same_policy = s.policy_version == chunk_.policy_version;
    emit(same_policy ? s.value : std::numeric_limits<float>::quiet_NaN(), EndReason::kNone);
  }
  if (split_before_next_) {
    memory_start_ = step_;
    split_before_next_ = false;
  }
  if (held_ == 0) {
    chunk_.producer_id = config_.producer_id;
    chunk_.run_id = config_.run_id;
    chunk_.episode_id = episode_id_;
    chunk_.first_step = step_;
    chunk_.memory_start = memory_start_;
    chunk_.policy_version = s.policy_version;
    const auto dim = static_cast<std::size_t>(config_.lstm_dim);
    chunk_.lstm_h.assign(dim, 0.0f);
    chunk_.lstm_c.assign(dim, 0.0f);
    if (dim > 0 && s.lstm_h != nullptr && s.lstm_c != nullptr) {
      std::memcpy(chunk_.lstm_h.data(), s.lstm_h, dim * sizeof(float));
      std::memcpy(chunk_.lstm_c.data(), s.lstm_c, dim * sizeof(float));
    }
  }
  const auto* obs_bytes = reinterpret_cast<const uint8_t*>(s.obs);
  chunk_.obs.insert(chunk_.obs.end(), obs_bytes, obs_bytes + config_.obs_dim * sizeof(float));
  chunk_.u.emplace_back(s.u.begin(), s.u.end());
  chunk_.log_prob.push_back(s.log_prob);
  chunk_.value.push_back(s.value);
  chunk_.reward.push_back(s.reward);
  chunk_.reward_terms.emplace_back(s.reward_terms.begin(), s.reward_terms.end());
  chunk_.collided.push_back(s.collided ? 1 : 0);
  chunk_.terminated.push_back(s.terminated ? 1 : 0);
  chunk_.truncated.push_back(s.truncated ? 1 : 0);
  ++held_;
  ++step_;
  ended_by_flag_ = s.terminated || s.truncated;
}

bool ChunkWriter::endEpisode(EndReason reason, float bootstrap_value, const EpisodeEnd& end) {
  if (!in_episode_) throw std::logic_error("ChunkWriter: endEpisode outside an episode");
  if (reason == EndReason::kNone) throw std::invalid_argument("ChunkWriter: endEpisode needs a reason");
  if ((reason == EndReason::kProducer) != (end.outcome == 0)) {
    throw std::invalid_argument("ChunkWriter: a simulator end needs its outcome, a producer end none");
  }
  for (const float x : end.position_m) {
    if (!std::isfinite(x)) throw std::invalid_argument("ChunkWriter: non-finite end position");
  }
  if (end.layout < -1 || end.movers < -1) {
    throw std::invalid_argument("ChunkWriter: end layout and movers must be >= -1 (-1: unknown)");
  }
  if (held_ == 0) {
    in_episode_ = false;
    ended_by_flag_ = false;
    return false;
  }
  const bool terminated = chunk_.terminated.back() != 0;
  const bool truncated = chunk_.truncated.back() != 0;
  const bool terminal_reason = reason == EndReason::kReachedGoal || reason == EndReason::kCrashed ||
                               reason == EndReason::kOutOfBounds;
  if (terminal_reason && !terminated) {
    throw std::invalid_argument("ChunkWriter: a terminal end reason needs a terminated last step");
  }
  if (!terminal_reason) {
    if (terminated) throw std::invalid_argument("ChunkWriter: the last step terminated; give its reason");
    if (reason == EndReason::kTimeLimit && !truncated) {
      throw std::invalid_argument("ChunkWriter: kTimeLimit needs a truncated last step");
    }
    if (!std::isfinite(bootstrap_value)) {
      throw std::invalid_argument("ChunkWriter: a truncated episode needs a finite bootstrap value");
    }
    chunk_.truncated.back() = 1;
  }
  emit(terminated ? 0.0f : bootstrap_value, reason, end);
  in_episode_ = false;
  ended_by_flag_ = false;
  return true;
}

void ChunkWriter::flush() {
  if (held_ > 0 && !ended_by_flag_) emit(std::numeric_limits<float>::quiet_NaN(), EndReason::kNone);
}

void ChunkWriter::resetMemory() { split_before_next_ = true; }

void ChunkWriter::emit(float bootstrap_value, EndReason reason, const EpisodeEnd& end) {
  chunk_.schema_version = kChunkSchemaVersion;
  chunk_.n = static_cast<int16_t>(held_);
  chunk_.obs_dim = static_cast<int16_t>(config_.obs_dim);
  chunk_.obs_length = static_cast<int32_t>(chunk_.obs.size());
  chunk_.lstm_dim = static_cast<int16_t>(config_.lstm_dim);
  chunk_.end_reason = static_cast<int8_t>(reason);
  chunk_.end_outcome = end.outcome;
  for (int k = 0; k < 3; ++k) chunk_.end_position[k] = end.position_m[static_cast<std::size_t>(k)];
  // Like end_outcome, 0 on a chunk that does not end the episode (EpisodeEnd says -1: unknown).
  const bool ends = reason != EndReason::kNone;
  chunk_.end_layout = ends ? end.layout : 0;
  chunk_.end_movers = ends ? end.movers : int8_t{0};
  chunk_.bootstrap_value = bootstrap_value;
  chunk_.sequence = sequence_->next();
  sink_(chunk_);
  held_ = 0;
  chunk_.obs.clear();
  chunk_.u.clear();
  chunk_.log_prob.clear();
  chunk_.value.clear();
  chunk_.reward.clear();
  chunk_.reward_terms.clear();
  chunk_.collided.clear();
  chunk_.terminated.clear();
  chunk_.truncated.clear();
}

LcmChunkPublisher::LcmChunkPublisher(lcm::LCM* lcm, Key key, std::string channel)
    : out_(lcm, std::move(key), std::move(channel)) {}

void LcmChunkPublisher::publish(const uavnav::rollout_chunk& chunk) {
  out_.publish(session_id_.load(), encodeChunk(chunk));
}

}  // namespace uav_nav_lcm
