// SlotCounter: late ticks and skipped periods of a realtime loop, on synthetic times.
#include "uav_sim/slot_counter.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using uav_sim::SlotCounter;

namespace {
constexpr int64_t kPeriod = 50'000'000;  // 50 ms
}

TEST(SlotCounter, TicksThatEndWithinTheirSlotAreNoOverrun) {
  SlotCounter c(kPeriod);
  for (int64_t k = 0; k < 10; ++k) c.tick(k * kPeriod, k * kPeriod + kPeriod);  // ends as the slot closes
  EXPECT_EQ(c.ticks(), 10u);
  EXPECT_EQ(c.overruns(), 0u);
}

TEST(SlotCounter, AStallMakesEveryTickWhoseSlotClosedDuringItLate) {
  // Tick 0 works 120 ms; ticks 1 and 2 were queued meanwhile and run right after it.
  SlotCounter c(kPeriod);
  c.tick(0, 120'000'000);
  c.tick(kPeriod, 121'000'000);       // its slot closed at 100 ms
  c.tick(2 * kPeriod, 122'000'000);   // its slot closes at 150 ms: on time
  c.tick(3 * kPeriod, 3 * kPeriod + 1'000'000);
  EXPECT_EQ(c.late(), 2u);
  EXPECT_EQ(c.skipped(), 0u);
  EXPECT_EQ(c.overruns(), 2u);
}

TEST(SlotCounter, PeriodsATimerSkippedCountEvenAtAnotherPhase) {
  SlotCounter c(kPeriod);
  c.tick(0, 1'000'000);
  c.tick(kPeriod, kPeriod + 1'000'000);
  // The timer restarts at 290 ms: the periods due at 100, 150, 200 and 250 ms got no tick.
  c.tick(290'000'000, 291'000'000);
  c.tick(340'000'000, 341'000'000);
  EXPECT_EQ(c.skipped(), 4u);
  EXPECT_EQ(c.late(), 0u);
  EXPECT_EQ(c.overruns(), 4u);
}

TEST(SlotCounter, RefusesANonPositivePeriod) {
  EXPECT_THROW(SlotCounter(0), std::invalid_argument);
  EXPECT_THROW(SlotCounter(-1), std::invalid_argument);
}
