// Counts the control periods of a realtime loop that missed their slot. Period k is due at its
// timer's expected time and owns the slot [due, due + period): a tick whose work ends after its
// slot has closed is late, and due times more than one period apart (a timer that fell too far
// behind skips ahead, as roscpp's does) leave the periods between without any tick at all.
// Times are nanoseconds of one monotonic clock. No ROS (uav_sim_node feeds it).
#pragma once

#include <cstdint>
#include <optional>

namespace uav_sim {

class SlotCounter {
 public:
  // Throws std::invalid_argument unless period_ns > 0.
  explicit SlotCounter(int64_t period_ns);

  // One tick: the time it was due and the time its work ended.
  void tick(int64_t due_ns, int64_t done_ns);

  uint64_t ticks() const { return ticks_; }
  uint64_t late() const { return late_; }        // ticks that ended after their slot
  uint64_t skipped() const { return skipped_; }  // periods that got no tick
  uint64_t overruns() const { return late_ + skipped_; }

 private:
  int64_t period_ns_;
  std::optional<int64_t> last_due_ns_;
  uint64_t ticks_ = 0, late_ = 0, skipped_ = 0;
};

}  // namespace uav_sim
