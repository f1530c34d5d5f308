// DESIGN 4.4 reward terms. The `goal` term carries the terminal outcome: +goal_reward on reaching
// the goal, crash_penalty on a crash or leaving the corridor (RewardTerms has five slots, as the
// LCM chunk does).
#include "uav_sim/reward.hpp"

#include <algorithm>
#include <cmath>

namespace uav_sim {

double progressDistance(const RewardParams& p, const Eigen::Vector3d& offset_m) {
  if (p.progress_mode == 2) {
    return std::abs(offset_m.x()) + p.progress_lateral_weight * offset_m.tail<2>().norm();
  }
  return offset_m.norm();
}

double goalShapingPotential(const RewardParams& p, double distance_m) {
  if (p.goal_shaping_coeff == 0.0) return 0.0;  // off (the default): no exp() per step
  const double u = distance_m / p.goal_shaping_width_m;
  return p.goal_shaping_coeff * std::exp(-u * u);
}

RewardTerms computeReward(const RewardParams& p, const RewardInputs& in) {
  RewardTerms r;
  if (in.reached_goal) {
    r.goal = p.goal_reward;
  } else if (in.crashed_or_out) {
    r.goal = p.crash_penalty;
  }
  r.collision = in.collided ? p.collision_penalty : 0.0;
  r.collision -= p.clearance_cost * std::max(0.0, p.clearance_m - in.nearest_return_m);
  r.stability = -p.stability_coeff * (in.roll_rad * in.roll_rad + in.pitch_rad * in.pitch_rad);
  r.smoothness = -p.smoothness_coeff * (in.velocity_world_mps - in.prev_velocity_world_mps).norm();
  if (p.progress_mode == 1) {
    // Potential -k*d with potential 0 at terminal states: k*(d_{t-1} - gamma*d_t).
    const double next_distance = in.terminated ? 0.0 : in.goal_distance_m;
    r.progress = p.progress_coeff * (in.prev_goal_distance_m - p.gamma * next_distance);
  } else {
    r.progress = p.progress_coeff * (in.prev_goal_distance_m - in.goal_distance_m);
  }
  r.progress += goalShapingPotential(p, in.goal_distance_m) - goalShapingPotential(p, in.prev_goal_distance_m);
  r.progress -= p.progress_time_cost + p.altitude_cost * in.altitude_error_m + p.lateral_cost * in.lateral_error_m;
  return r;
}

}  // namespace uav_sim
