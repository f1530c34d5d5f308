// The fast-path producer (DESIGN 3): N simulated corridors (uav_sim::BatchSimulator) stepped in
// one thread by the batched policy (dual_memory_policy::PolicyBatch), every step recorded into
// rollout chunks (uav_nav_lcm::ChunkWriter, one per environment). No LCM socket and no ROS here:
// chunks leave through the sink, announces come in through onAnnounce(); rollout_worker.cpp
// wires both to LCM. docs/rollout_worker.md states the rules; the short form:
//
// - One tick: observation of every env (the one builder) -> PolicyBatch step -> u sampled per
//   env, log N(u; mean, std) as the trainer computes it -> setpoint clip(u,-1,1)*limits ->
//   BatchSimulator step -> one StepRecord per env that moved. An env whose last step ended its
//   episode is reset by that BatchSimulator step instead; the policy's value of its terminal
//   observation, taken in the same tick, is the bootstrap of a truncated episode (0 at a
//   termination), and its policy memory restarts for the new episode.
// - Quota (on-policy): a tick runs only while the quota of the current version is not used up
//   (a tick takes up to N steps, so the last one may pass it by < N). When it is used up every
//   held step is emitted at once (bootstrap NaN where the next value is not known).
// - Weight swap (a newer announce whose file verifies): the old policy first settles the
//   episodes whose terminal observation still waits for its value (a value pass that leaves the
//   memory as it is), every writer flushes, then the new weights take over the memory
//   (PolicyBatch::continueFrom: LSTM state kept, attention rebuilt from each env's last
//   n_layers*(W-1) observations). Episodes in flight go on (ending them would make every
//   episode shorter than quota/N steps and none could reach the goal) and their memory spans
//   the whole episode as in deployment; the chunk after the swap carries the LSTM state before
//   its first step and keeps memory_start, so the trainer replays it exactly.
// - Imitation data (params.expert, deterministic only; docs/imitation.md): one OraclePilot per
//   env labels every step; the step flies the label (plus expert_noise) with probability
//   expert_share, else the policy's mean, and the demo sink gets (observation, label, flown).
//
// Not thread-safe: one thread calls everything.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dual_memory_policy/observation.hpp"
#include "dual_memory_policy/policy.hpp"
#include "demo_file.hpp"
#include "dual_memory_policy/sampler.hpp"
#include "params.hpp"
#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"
#include "uav_nav_lcm/producer_status.hpp"
#include "uav_sim/batch_simulator.hpp"
#include "uav_sim/episode_metrics.hpp"
#include "uav_sim/oracle_pilot.hpp"

namespace rollout_worker {

struct WorkerStats {
  int64_t steps = 0;          // environment steps recorded (sent or held)
  int64_t ticks = 0;
  int64_t chunks = 0;         // chunks handed to the sink
  int64_t episodes = 0;       // episodes ended (any reason)
  int64_t goals = 0;
  int64_t crashes = 0;
  int64_t out_of_bounds = 0;
  int64_t time_limits = 0;
  int64_t producer_ends = 0;  // ended by finish()
  int64_t collisions = 0;     // contact events
  int64_t finished = 0;       // episodes the simulator ended (goal, crash, out, time limit)
  double return_sum = 0.0;    // raw returns of the finished episodes
  // Finished episodes by uav_sim::EpisodeOutcome (index = its code; [0] stays 0).
  std::array<int64_t, uav_sim::kNumEpisodeOutcomes> outcomes{};
  int64_t adoptions = 0;      // weight files taken into use
  int64_t refusals = 0;       // weight files refused (old weights kept)
  int64_t expert_steps = 0;   // steps the expert flew (params.expert)
};

enum class AnnounceOutcome {
  kIgnored,   // same version again (maybe a larger quota): nothing to load
  kAdopted,   // a new version (or session) whose file verified: now in use
  kRefused,   // its file failed a check: the worker waits (no steps with old weights for it)
};

// An episode the simulator ended (not one ended by finish()), for the episodes CSV.
struct EpisodeRow {
  int64_t episode_id = 0;  // as in its chunks; with a fixed episode list (params.episodes) its index
  uav_sim::EpisodeSummary summary;
};

class RolloutWorker {
 public:
  using Sink = uav_nav_lcm::ChunkWriter::Sink;
  using EpisodeSink = std::function<void(const EpisodeRow&)>;
  using DemoSink = std::function<void(const DemoRecord&)>;

  // Throws std::invalid_argument for bad parameters (layouts, sizes). params.episodes > 0 flies
  // that fixed list of episodes (episode j: layouts[j % L], seed + j) instead of endless ones.
  // episode_sink (may be empty) receives every episode the simulator ends; demo_sink (may be
  // empty) every recorded step with the expert's label (params.expert set).
  RolloutWorker(const WorkerParams& params, Sink sink, int64_t run_id, EpisodeSink episode_sink = nullptr,
                DemoSink demo_sink = nullptr);
  ~RolloutWorker();
  RolloutWorker(const RolloutWorker&) = delete;
  RolloutWorker& operator=(const RolloutWorker&) = delete;

  // Handles a verified announce (AnnounceReceiver): a new version or session settles the
  // episodes of the old policy, flushes every writer, then loads and checks the file (its
  // SHA-256 must equal info.sha256, the loader's full validation, the file's policy version
  // must equal info.version, and its action limits, observation size, variant and t_max must
  // fit the simulator). A refused file is retried when the same version is announced again.
  // *error says why a file was refused.
  AnnounceOutcome onAnnounce(const uav_nav_lcm::AnnounceInfo& info, std::string* error = nullptr);

  // True when the current version's file is in use and its quota is not used up.
  bool canStep() const;
  // Steps still allowed with the current version (0 before the first adoption).
  int64_t quotaRemaining() const;
  // What to report while the current version's quota is used up (every step of it sent);
  // nullopt while the worker may step, before the first adoption and while a refused file waits.
  std::optional<uav_nav_lcm::QuotaWait> waiting() const;

  // One tick of every environment; returns the steps recorded (0 if !canStep()). When the
  // tick uses up the quota, every held step is emitted.
  int tick();

  // Shutdown: one value-only pass of the policy, then every episode in flight ends (a
  // producer truncation with that value as bootstrap, or its own terminal reason).
  void finish();

  // Fixed episode list: every episode has been flown to its end (the last terminal
  // observations are ended by the next tick() or by finish()). Always false otherwise.
  bool allEpisodesFlown() const { return params_.episodes > 0 && batch_->allIdle(); }

  const WorkerStats& stats() const { return stats_; }
  int32_t policyVersion() const { return version_; }
  const uav_sim::Simulator& env(int i) const { return batch_->env(i); }

 private:
  struct Loaded;
  std::unique_ptr<Loaded> load(const uav_nav_lcm::AnnounceInfo& info, std::string* error) const;
  void buildObservations();
  void policyStep();  // memory (h, c) before the step saved, outputs in out_
  // The expert's action for env i's state into expert_u_; with probability expert_share it
  // replaces the policy's in u_ (plus expert_noise).
  void labelStep(int i);
  // Ends env i's episode in its writer and the statistics; the simulator's end (a terminal or
  // truncated last step) or kProducer.
  void endEpisode(int i, uav_nav_lcm::EndReason reason, float bootstrap_value);
  // Starts env i's episode in its metrics and (once they exist) its writer.
  void beginEpisode(int i);
  // Chunk episode ids count per worker; with a fixed episode list they are the list index.
  int64_t nextEpisodeId(int i);
  // Ends the episodes whose terminal observation waits (a value pass of the current policy if
  // one of them was truncated, memory untouched), then flushes every writer.
  void settle();

  WorkerParams params_;
  Sink sink_;
  int64_t run_id_;
  int num_envs_;
  std::unique_ptr<uav_sim::BatchSimulator> batch_;
  std::unique_ptr<dual_memory_policy::PolicyBatch> policy_;
  std::array<float, dual_memory_policy::kActDim> limits_{};
  dual_memory_policy::GaussianSampler sampler_;
  uav_nav_lcm::QuotaGate gate_;
  // What is loaded: the gate's version once onAnnounce succeeded.
  int32_t version_ = -1;
  bool loaded_matches_gate_ = false;

  std::shared_ptr<uav_nav_lcm::SequenceCounter> sequence_;
  std::vector<uav_nav_lcm::ChunkWriter> writers_;  // created at the first adoption (lstm size)
  int lstm_dim_ = -1;
  int64_t next_episode_id_ = 0;

  std::vector<dual_memory_policy::Observation> obs_;          // (N) contiguous, the policy's input
  std::vector<dual_memory_policy::PolicyOutput> out_;         // (N)
  std::vector<float> h_before_, c_before_;                    // (N * lstm_dim)
  std::vector<dual_memory_policy::Action> u_;                 // (N)
  std::vector<float> log_prob_;                               // (N)
  std::vector<uav_sim::EpisodeMetrics> metrics_;              // (N) of the episode in flight
  EpisodeSink episode_sink_;
  DemoSink demo_sink_;
  std::vector<std::unique_ptr<uav_sim::OraclePilot>> experts_;  // (N) with params.expert, else empty
  std::vector<dual_memory_policy::Action> expert_u_;            // (N)
  std::vector<uint8_t> expert_flew_;                            // (N)
  std::mt19937_64 mix_rng_;
  std::bernoulli_distribution expert_mix_;
  std::normal_distribution<float> expert_noise_;
  uav_sim::BatchSimulator::Actions setpoints_;
  WorkerStats stats_;
};

}  // namespace rollout_worker
