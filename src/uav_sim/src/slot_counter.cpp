#include "uav_sim/slot_counter.hpp"

#include <stdexcept>

namespace uav_sim {

SlotCounter::SlotCounter(int64_t period_ns) : period_ns_(period_ns) {
  if (period_ns <= 0) throw std::invalid_argument("slot counter: the period must be positive");
}

void SlotCounter::tick(int64_t due_ns, int64_t done_ns) {
  ++ticks_;
  if (done_ns - due_ns > period_ns_) ++late_;
  if (last_due_ns_) {
    // Whole periods between the two due times, rounded: a timer that skips ahead restarts at
    // an arbitrary phase.
    const int64_t periods = (due_ns - *last_due_ns_ + period_ns_ / 2) / period_ns_;
    if (periods > 1) skipped_ += static_cast<uint64_t>(periods - 1);
  }
  last_due_ns_ = due_ns;
}

}  // namespace uav_sim
