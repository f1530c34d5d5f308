// How the policy node answers a scan once its odometry and episode message are matched
// (docs/policy_node.md): repeated stamps, the ~stream join and quota, the memory resets, what a
// step's output becomes and what ~enable publishes. Stamps are ROS stamps in ns. No ROS headers:
// policy_ros.cpp asks these rules in the order of the header and only publishes what they say;
// test/test_answer_rules.cpp checks them without a master.
#pragma once

#include "node_logic.hpp"

#include <cstdint>
#include <optional>

namespace dual_memory_policy {
namespace node {

struct AnswerCounters {
  uint64_t steps = 0;              // policy steps taken
  uint64_t published = 0;          // policy setpoints published
  uint64_t zero_setpoints = 0;     // safety zeros published (silence, non-finite, no goal)
  uint64_t duplicate_scans = 0;    // a stamp already answered: the last setpoint sent again
  uint64_t nonfinite_outputs = 0;  // network output or sample not finite
  uint64_t memory_resets = 0;
  uint64_t withheld_scans = 0;     // ~stream: observations left unanswered at the step quota
};

// What a policy step's output becomes.
struct StepVerdict {
  enum class ToStream {
    kNothing,
    kActed,          // ~stream: a finite step on a non-terminal observation (acted())
    kTerminalValue,  // ~stream: V(terminal observation) (terminalValue())
  };
  ToStream to_stream = ToStream::kNothing;
  bool publish_zero = false;  // non-finite output: a zero setpoint, and the memory restarts
  bool memory_reset = false;  // the memory started from zero at this step (StepRecord)
  bool gap = false;           // the episode advanced by more than one step meanwhile
};

class AnswerRules {
 public:
  AnswerRules(int t_max, bool stream, bool enabled)
      : memory_rule_(t_max), stream_(stream), enabled_(enabled) {}

  // ---- before the step, in this order ----
  // 1. The stamp of the last policy step again (the simulator republishing a first scan): the
  //    last answer goes out again (republishesLast()) without a second step.
  bool isDuplicate(int64_t stamp_ns);
  bool republishesLast() const { return enabled_ && have_answer_; }
  // 2. ~stream: the outcome of the step waiting for this observation is joined once per stamp
  //    (a withheld scan is answered again later).
  bool joinsOutcome(int64_t stamp_ns);
  // 3. Whether a model offered meanwhile flies from this scan: streaming, a terminal observation
  //    is answered by the version whose steps led to it (its value bootstraps them); a new
  //    version takes over at the next episode's first step.
  bool adoptsModel(bool terminal) const { return !(stream_ && terminal); }
  // 4. (Sensor silence: SensorWatch. No goal or no transform: answered(true).)
  // 5. ~stream: a non-terminal observation is a streamed action: it asks the version's step
  //    quota, and its step must continue the streamed episode (6).
  bool streamed(bool terminal) const { return stream_ && !terminal; }
  //    True if the scan is withheld: the quota is used up, so no answer and the lockstep
  //    simulator waits for the next version (counted once per stamp). False clears the wait.
  bool withholds(int64_t stamp_ns, bool quota_used_up);
  bool withholding() const { return withheld_.has_value(); }
  // 6. Whether the memory starts afresh before this step: EpisodeMemoryRule, or a streamed step
  //    that cannot continue its chunk's episode (stream_break). Counted.
  bool resetsBeforeStep(const std::optional<EpisodeInfo>& episode, int memory_steps,
                        bool stream_break);

  // ---- after the step ----
  // finite: u, log-std and value all finite. A non-finite output restarts the memory (a NaN in
  // the LSTM state or the key/value cache would stay there); the caller resets the policy.
  StepVerdict stepped(int64_t stamp_ns, const std::optional<EpisodeInfo>& episode, bool terminal,
                      bool reset_before, bool finite);
  // The memory restarted for another reason (sensors back, a swap to another memory layout).
  void memoryReset();
  void setTMax(int t_max) { memory_rule_.setTMax(t_max); }

  // ---- publishing ----
  // A scan got its answer (zero: a safety zero): true if it is published now (enabled).
  bool answered(bool zero);
  // The watchdog's zero setpoint: true if published.
  bool watchdogZero();
  // ~enable: true if the latest answer, made while disabled and not during a silence, goes
  // out now (a lockstep simulator paused by ~enable false waits for it).
  bool setEnabled(bool enabled, bool silent);
  bool enabled() const { return enabled_; }

  // Whether a non-finite output came since the last call (the periodic diagnostics report).
  bool nonfiniteSinceLastReport();
  const AnswerCounters& counters() const { return counters_; }
  uint64_t gaps() const { return memory_rule_.gaps(); }
  uint32_t memoryStartStep() const { return memory_rule_.memoryStartStep(); }

 private:
  EpisodeMemoryRule memory_rule_;
  bool stream_;
  bool enabled_;
  int64_t last_stepped_ns_ = 0, last_joined_ns_ = 0;  // 0: none yet
  std::optional<int64_t> withheld_;
  bool have_answer_ = false;
  bool answer_published_ = false;
  AnswerCounters counters_;
  uint64_t nonfinite_reported_ = 0;
};

}  // namespace node
}  // namespace dual_memory_policy
