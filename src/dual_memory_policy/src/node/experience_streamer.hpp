// The policy node as a training producer (docs/training_ros.md): in
// explore mode with the simulator in lockstep it joins each policy step with the outcome the
// simulator reports with the next observation (the `episode` message of that stamp), streams
// the steps as rollout_chunk messages over LCM, follows the trainer's policy_announce messages
// and stops at the announced step quota, saying so in a producer_status while it waits
// (liveness, docs/lcm_protocol.md). No ROS headers: policy_ros.cpp maps messages onto it and
// test/test_experience_stream.cpp drives it without a master or a socket.
//
// Threads: ExperienceStream belongs to the control thread.
#pragma once

#include "node_logic.hpp"

#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"
#include "uav_nav_lcm/producer_status.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dual_memory_policy {
namespace node {

// The announce a model was loaded for: chunks of its steps carry this session and version.
struct AnnouncedVersion {
  int64_t session_id = 0;
  int32_t version = 0;
  int32_t quota = 0;
};

// What the simulator's `episode` message says about the step that led to an observation.
struct StepOutcome {
  uint32_t episode_id = 0;
  uint32_t step = 0;  // of the observation; the step that led to it is step - 1
  float reward = 0.0f;  // raw
  uav_nav_lcm::RewardTermArray reward_terms{};  // uav_nav_lcm::rewardTermArray()
  bool collided = false;
  bool terminated = false;
  bool truncated = false;
  bool reached_goal = false;  // the causes of `terminated`; a crash is the remaining one
  bool out_of_bounds = false;
  // EpisodeStep.outcome (uav_sim::EpisodeOutcome code, non-zero on the step that ends an
  // episode) and the vehicle position of the observation (odometry pose, m).
  uint8_t outcome = 0;
  std::array<float, 3> position_m{};
  int32_t layout_id = -1;  // EpisodeStep.layout_id, the simulator's layout of the episode
};

struct StreamCounters {
  uint64_t steps = 0;        // steps handed to the chunk writer
  uint64_t chunks = 0;       // chunks emitted
  uint64_t episodes = 0;     // episodes ended with a reason (goal, crash, out, time limit)
  uint64_t breaks = 0;       // steps whose outcome never arrived: their episode is abandoned
  uint64_t adoptions = 0;    // announced versions flown
};

// Join, chunking and quota of one vehicle's experience. Per new observation stamp the node calls
// observe() (once), then, unless the observation is terminal, mayAct(); if that says yes it steps
// the policy and calls acted(); on a terminal observation it steps the policy for its value and
// calls terminalValue().
class ExperienceStream {
 public:
  using Sink = std::function<void(const uavnav::rollout_chunk&, int64_t session_id)>;

  enum class Joined {
    kNothing,          // no step was waiting for this observation
    kContinues,        // the waiting step was added; the episode goes on
    kEnded,            // ... and terminated the episode (bootstrap 0)
    kAwaitsBootstrap,  // ... and truncated it: terminalValue() ends it with V(this observation)
    kBroken,           // the waiting step's outcome is not this observation's: episode abandoned
  };

  // status_sink gets the producer_status messages (uav_nav_lcm::statusSink over LCM).
  ExperienceStream(int64_t producer_id, int64_t run_id, Sink sink,
                   uav_nav_lcm::StatusReporter::Sink status_sink);

  // A model loaded for `announced` flies from now on (with the memory it took over, or fresh
  // memory: the next acted() step says which by its memory_reset). Steps held for the
  // previous version are emitted first (signed with its session). Throws std::invalid_argument
  // if lstm_dim differs from the first model's (the chunk layout is fixed per run).
  void onPolicyAdopted(const AnnouncedVersion& announced, int lstm_dim);
  // A repeated announce of the flying version may raise its quota; others are ignored here.
  void onAnnounce(const uav_nav_lcm::AnnounceInfo& info);

  // outcome: the `episode` message with the observation's stamp, nullptr if there is none.
  Joined observe(const StepOutcome* outcome);
  // True if a step on this (non-terminal) observation could not continue the streamed episode
  // with the memory as it is: the node resets its memory first, and a new episode starts here.
  bool needsMemoryReset(const EpisodeInfo& episode) const;
  // Whether the policy may act on a non-terminal observation: an announced version flies and its
  // quota is not used up. When it says no, the held steps are emitted (bootstrap NaN) once and
  // the wait is reported.
  bool mayAct();
  // The quota of the flying version is used up and its steps are sent: what to report.
  std::optional<uav_nav_lcm::QuotaWait> waiting() const;
  // Sends the wait's status again once its period has passed (call it now and then, e.g. from a
  // timer on the control thread: a status can be lost too).
  void reportStatus(uav_nav_lcm::StatusReporter::Clock::time_point now = uav_nav_lcm::StatusReporter::Clock::now());
  // The policy acted on a non-terminal observation (rec.episode set): the step waits for its
  // outcome and takes one step of the quota.
  void acted(const StepRecord& rec);
  // V(terminal observation) for a truncated episode (kAwaitsBootstrap).
  void terminalValue(float value);
  // Emits every held step (shutdown); episodes in flight are closed by the trainer's timeout.
  void flush();

  bool hasPolicy() const { return writer_ != nullptr; }
  int64_t quotaRemaining() const { return writer_ ? gate_.remaining() : 0; }
  int32_t version() const { return announced_.version; }
  const StreamCounters& counters() const { return counters_; }
  int64_t statusesSent() const { return status_.sent(); }

 private:
  struct Pending {
    Observation obs{};
    Action u{};
    float log_prob = 0.0f;
    float value = 0.0f;
    int32_t version = 0;
    EpisodeInfo episode;
    bool memory_reset = false;
    std::vector<float> lstm_h, lstm_c;
  };

  bool continues(const EpisodeInfo& episode) const;
  void breakEpisode();

  int64_t producer_id_, run_id_;
  Sink sink_;
  std::shared_ptr<uav_nav_lcm::SequenceCounter> sequence_;
  std::unique_ptr<uav_nav_lcm::ChunkWriter> writer_;
  int lstm_dim_ = -1;
  uav_nav_lcm::QuotaGate gate_;
  AnnouncedVersion announced_;
  int64_t next_episode_id_ = 0;
  // The simulator episode the writer's episode follows and the step it expects next.
  std::optional<uint32_t> writer_episode_;
  uint32_t next_step_ = 0;
  std::optional<Pending> pending_;
  Pending spare_;  // keeps the buffers of the last pending step for the next one
  bool awaits_bootstrap_ = false;
  uav_nav_lcm::EpisodeEnd end_;  // of the truncated episode that awaits its bootstrap
  float last_value_ = 0.0f;  // value of the last added step
  bool flushed_ = false;
  uav_nav_lcm::StatusReporter status_;
  StreamCounters counters_;
};

}  // namespace node
}  // namespace dual_memory_policy
