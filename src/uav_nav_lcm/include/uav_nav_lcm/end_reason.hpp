// rollout_chunk.end_reason (docs/lcm_protocol.md) and the one mapping of a simulator's episode end
// onto it, shared by both producers (policy_node ~stream, rollout_worker).
#pragma once

#include <cstdint>

namespace uav_nav_lcm {

enum class EndReason : int8_t {
  kNone = 0,
  kReachedGoal = 1,
  kCrashed = 2,
  kOutOfBounds = 3,
  kTimeLimit = 4,
  kProducer = 5,  // the producer ended the episode (e.g. an external reset): truncation
};

// The end reason of the step that led to an observation, from the simulator's flags on it
// (uav_sim::StepInfo, uav_nav_msgs::EpisodeStep or a copy with the same field names): a
// termination's cause (goal, out of bounds, else a crash), a truncation's time limit, kNone while
// the episode goes on.
template <class StepFlags>
constexpr EndReason simulatorEndReason(const StepFlags& s) {
  if (s.terminated) {
    if (s.reached_goal) return EndReason::kReachedGoal;
    if (s.out_of_bounds) return EndReason::kOutOfBounds;
    return EndReason::kCrashed;  // the simulator's remaining terminal cause
  }
  return s.truncated ? EndReason::kTimeLimit : EndReason::kNone;
}

}  // namespace uav_nav_lcm
