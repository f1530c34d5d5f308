#include "answer_rules.hpp"

namespace dual_memory_policy {
namespace node {

bool AnswerRules::isDuplicate(int64_t stamp_ns) {
  if (last_stepped_ns_ == 0 || stamp_ns != last_stepped_ns_) return false;
  ++counters_.duplicate_scans;
  return true;
}

bool AnswerRules::joinsOutcome(int64_t stamp_ns) {
  if (!stream_ || last_joined_ns_ == stamp_ns) return false;
  last_joined_ns_ = stamp_ns;
  return true;
}

bool AnswerRules::withholds(int64_t stamp_ns, bool quota_used_up) {
  if (!quota_used_up) {
    withheld_.reset();
    return false;
  }
  if (withheld_ != stamp_ns) ++counters_.withheld_scans;
  withheld_ = stamp_ns;
  return true;
}

bool AnswerRules::resetsBeforeStep(const std::optional<EpisodeInfo>& episode, int memory_steps,
                                   bool stream_break) {
  const bool reset = memory_rule_.needsReset(episode, memory_steps) || stream_break;
  if (reset) ++counters_.memory_resets;
  return reset;
}

StepVerdict AnswerRules::stepped(int64_t stamp_ns, const std::optional<EpisodeInfo>& episode,
                                 bool terminal, bool reset_before, bool finite) {
  ++counters_.steps;
  last_stepped_ns_ = stamp_ns;
  StepVerdict v;
  const uint64_t gaps_before = memory_rule_.gaps();
  v.memory_reset = memory_rule_.stepped(episode, reset_before);
  v.gap = memory_rule_.gaps() != gaps_before;
  if (stream_ && terminal) {
    v.to_stream = StepVerdict::ToStream::kTerminalValue;  // its value bootstraps the episode
  } else if (streamed(terminal) && finite) {
    v.to_stream = StepVerdict::ToStream::kActed;
  }
  if (!finite) {
    ++counters_.nonfinite_outputs;
    memoryReset();
    v.publish_zero = true;
  }
  return v;
}

void AnswerRules::memoryReset() {
  memory_rule_.memoryReset();
  ++counters_.memory_resets;
}

bool AnswerRules::answered(bool zero) {
  have_answer_ = true;
  answer_published_ = enabled_;
  if (enabled_) ++(zero ? counters_.zero_setpoints : counters_.published);
  return enabled_;
}

bool AnswerRules::watchdogZero() {
  if (enabled_) ++counters_.zero_setpoints;
  return enabled_;
}

bool AnswerRules::setEnabled(bool enabled, bool silent) {
  const bool was_enabled = enabled_;
  enabled_ = enabled;
  if (!enabled_ || was_enabled || !have_answer_ || answer_published_ || silent) return false;
  answer_published_ = true;
  ++counters_.published;
  return true;
}

bool AnswerRules::nonfiniteSinceLastReport() {
  const bool news = counters_.nonfinite_outputs != nonfinite_reported_;
  nonfinite_reported_ = counters_.nonfinite_outputs;
  return news;
}

}  // namespace node
}  // namespace dual_memory_policy
