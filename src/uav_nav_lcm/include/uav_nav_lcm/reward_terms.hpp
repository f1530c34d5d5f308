// rollout_chunk.reward_terms: the simulator's reward terms in their wire order, made in one place
// for both producers (the fast path reads uav_sim::RewardTerms, policy_node the EpisodeStep fields).
#pragma once

#include <array>

namespace uav_nav_lcm {

constexpr int kNumTerms = 5;

using RewardTermArray = std::array<float, kNumTerms>;

inline RewardTermArray rewardTermArray(double goal, double collision, double stability,
                                       double smoothness, double progress) {
  return {static_cast<float>(goal), static_cast<float>(collision), static_cast<float>(stability),
          static_cast<float>(smoothness), static_cast<float>(progress)};
}

}  // namespace uav_nav_lcm
