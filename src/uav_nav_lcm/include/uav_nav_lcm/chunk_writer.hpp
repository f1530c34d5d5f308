// Producer side of the rollout stream: accumulates the steps of one episode and emits
// uavnav::rollout_chunk messages of up to 32 steps (docs/lcm_protocol.md).
//
// A full chunk is held until the next step arrives, so that its bootstrap_value can be that
// step's value (same policy version); an episode end emits at once with the bootstrap the
// producer gives. flush() (the producer's step quota is used up) emits the partial chunk with
// bootstrap NaN. One ChunkWriter per stream of episodes that is stepped by one thread; several
// writers (one per environment) may share a producer id and run id if they share a
// SequenceCounter, which is then the only shared state (atomic).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <uavnav/rollout_chunk.hpp>

#include "uav_nav_lcm/end_reason.hpp"
#include "uav_nav_lcm/envelope.hpp"
#include "uav_nav_lcm/reward_terms.hpp"
#include "uav_nav_lcm/sealed_publisher.hpp"

namespace uav_nav_lcm {

// rollout_chunk.schema_version (the envelope and the announce keep kSchemaVersion).
constexpr int16_t kChunkSchemaVersion = 3;
constexpr int kActDim = 4;
constexpr int kMaxChunkSteps = 32;

// How an episode ended, carried by the chunk that ends it (rollout_chunk.end_outcome,
// end_position, end_layout and end_movers). The outcome numbers are the simulator's
// (uav_sim::EpisodeOutcome); this library passes them on and checks only that one is given for
// a simulator end (kReachedGoal .. kTimeLimit) and none for kProducer.
struct EpisodeEnd {
  int8_t outcome = 0;
  std::array<float, 3> position_m{};  // vehicle position in map after the last step
  int32_t layout = -1;  // the episode's uav_sim layout id, -1 unknown
  int8_t movers = -1;   // moving obstacles in the episode's world, -1 unknown
};

// One control step: the observation, what the policy did with it, and the outcome.
struct StepRecord {
  const float* obs = nullptr;  // obs_dim floats, valid during addStep
  std::array<float, kActDim> u{};
  float log_prob = 0.0f;
  float value = 0.0f;
  float reward = 0.0f;  // raw
  RewardTermArray reward_terms{};  // rewardTermArray()
  bool collided = false;
  bool terminated = false;
  bool truncated = false;
  int32_t policy_version = 0;
  // LSTM (h, c) before this step, lstm_dim floats each; read only for a chunk's first step,
  // may be null without an LSTM.
  const float* lstm_h = nullptr;
  const float* lstm_c = nullptr;
};

// The chunk sequence number of one (producer_id, run_id) stream, shared by its writers.
class SequenceCounter {
 public:
  int64_t next() { return next_.fetch_add(1); }
  int64_t peek() const { return next_.load(); }

 private:
  std::atomic<int64_t> next_{0};
};

struct ChunkWriterConfig {
  int64_t producer_id = 0;
  int64_t run_id = 0;  // new on every producer start (see newRunId())
  int obs_dim = 369;
  int lstm_dim = 0;  // 0 for variants without an LSTM
  int steps_per_chunk = kMaxChunkSteps;
};

// A run id that differs on every start: nanoseconds since the epoch xor a random device draw.
int64_t newRunId();

class ChunkWriter {
 public:
  using Sink = std::function<void(const uavnav::rollout_chunk&)>;

  // Throws std::invalid_argument for sizes out of range.
  ChunkWriter(const ChunkWriterConfig& config, Sink sink,
              std::shared_ptr<SequenceCounter> sequence = nullptr);

  // Starts episode episode_id at step 0. A previous episode that was not ended with
  // endEpisode is abandoned: its held steps are flushed (bootstrap NaN) and the trainer closes
  // it by timeout, so end episodes explicitly.
  void beginEpisode(int64_t episode_id);

  // Appends the next step of the current episode. Throws std::logic_error without an episode
  // or after a step that terminated/truncated (call endEpisode first).
  void addStep(const StepRecord& step);

  // Ends the episode after its last added step. bootstrap_value: V(observation after the last
  // step) for kTimeLimit/kProducer (must be finite), ignored for terminal reasons. kProducer
  // marks the last step truncated. end: the outcome (non-zero unless kProducer, 0 for it), the
  // finite end position, layout and movers >= -1. Returns false if there was no step left to
  // carry the end (e.g. right after flush()): the trainer then closes the episode by timeout.
  bool endEpisode(EndReason reason, float bootstrap_value, const EpisodeEnd& end);

  // Emits the steps held so far (bootstrap NaN): call when the step quota is used up.
  void flush();

  // The producer's memory (LSTM state, attention cache, position) restarts at the next step,
  // e.g. after a weight swap that does not rebuild the cache: the next step begins a chunk
  // with memory_start = its step index.
  void resetMemory();

  bool inEpisode() const { return in_episode_; }
  int64_t episodeId() const { return episode_id_; }
  int32_t episodeStep() const { return step_; }

 private:
  void emit(float bootstrap_value, EndReason reason, const EpisodeEnd& end = EpisodeEnd{});

  ChunkWriterConfig config_;
  Sink sink_;
  std::shared_ptr<SequenceCounter> sequence_;
  uavnav::rollout_chunk chunk_;  // the steps held, n = held_
  int held_ = 0;
  bool in_episode_ = false;
  bool ended_by_flag_ = false;  // last step terminated/truncated: only endEpisode may follow
  bool split_before_next_ = false;  // memory reset: next step starts a new chunk
  int64_t episode_id_ = 0;
  int32_t step_ = 0;
  int32_t memory_start_ = 0;
};

// Sink that seals each chunk in a signed_envelope and publishes it on <prefix>ROLLOUT.
class LcmChunkPublisher {
 public:
  LcmChunkPublisher(lcm::LCM* lcm, Key key, std::string channel);
  void setSession(int64_t session_id) { session_id_.store(session_id); }
  void publish(const uavnav::rollout_chunk& chunk);
  ChunkWriter::Sink sink() { return [this](const uavnav::rollout_chunk& c) { publish(c); }; }
  int64_t published() const { return out_.published(); }
  int64_t failures() const { return out_.failures(); }

 private:
  SealedPublisher out_;
  std::atomic<int64_t> session_id_{0};
};

// Encodes a chunk (fingerprint included), as the publisher does before sealing.
inline std::vector<uint8_t> encodeChunk(const uavnav::rollout_chunk& chunk) { return encodeMessage(chunk); }

}  // namespace uav_nav_lcm
