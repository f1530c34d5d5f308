#include <gtest/gtest.h>

#include "uav_nav_lcm/end_reason.hpp"

namespace {

using uav_nav_lcm::EndReason;
using uav_nav_lcm::simulatorEndReason;

struct Flags {
  bool terminated = false;
  bool truncated = false;
  bool reached_goal = false;
  bool out_of_bounds = false;
};

TEST(SimulatorEndReason, test_each_terminal_cause_maps_to_its_reason_and_a_crash_is_the_rest) {
  EXPECT_EQ(simulatorEndReason(Flags{true, false, true, false}), EndReason::kReachedGoal);
  EXPECT_EQ(simulatorEndReason(Flags{true, false, false, true}), EndReason::kOutOfBounds);
  EXPECT_EQ(simulatorEndReason(Flags{true, false, false, false}), EndReason::kCrashed);
}

TEST(SimulatorEndReason, test_truncation_is_the_time_limit_and_a_running_episode_has_none) {
  EXPECT_EQ(simulatorEndReason(Flags{false, true, false, false}), EndReason::kTimeLimit);
  EXPECT_EQ(simulatorEndReason(Flags{}), EndReason::kNone);
}

TEST(SimulatorEndReason, test_termination_wins_over_a_truncation_flag_on_the_same_step) {
  EXPECT_EQ(simulatorEndReason(Flags{true, true, true, false}), EndReason::kReachedGoal);
}

}  // namespace
