#include <gtest/gtest.h>

#include "uav_nav_lcm/reward_terms.hpp"

namespace {

TEST(RewardTermArray, test_terms_stand_in_wire_order_goal_collision_stability_smoothness_progress) {
  const uav_nav_lcm::RewardTermArray a = uav_nav_lcm::rewardTermArray(1.0, 2.0, 3.0, 4.0, 0.25);
  EXPECT_EQ(a, (uav_nav_lcm::RewardTermArray{1.0f, 2.0f, 3.0f, 4.0f, 0.25f}));
}

}  // namespace
