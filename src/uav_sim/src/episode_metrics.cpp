#include "uav_sim/episode_metrics.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace uav_sim {

double EpisodeSummary::pathEfficiency() const {
  if (outcome != EpisodeOutcome::kReachedGoal || !(path_length_m > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return (goal_m - start_m).norm() / path_length_m;
}

double EpisodeMetrics::curvature_per_m(const Eigen::Vector2d& v, const Eigen::Vector2d& a) {
  const double speed = v.norm();
  if (speed < kMinCurvatureSpeed_mps) return 0.0;
  return std::abs(v.x() * a.y() - v.y() * a.x()) / (speed * speed * speed);
}

void EpisodeMetrics::begin(const EpisodeStart& start, const VehicleState& state, double control_period_s) {
  summary_ = EpisodeSummary{};
  summary_.layout_id = start.layout_id;
  summary_.seed = start.seed;
  summary_.start_m = start.start_m;
  summary_.goal_m = start.goal_m;
  summary_.end_m = state.position_m;
  summary_.closest_goal_m = (state.position_m - start.goal_m).norm();
  period_s_ = control_period_s;
  prev_position_m_ = state.position_m;
  prev_velocity_mps_ = (state.orientation * state.linear_velocity_body_mps).head<2>();
}

void EpisodeMetrics::addStep(const StepInfo& info, const VehicleState& state) {
  const Eigen::Vector2d v = (state.orientation * state.linear_velocity_body_mps).head<2>();
  summary_.smoothness_per_m += curvature_per_m(v, (v - prev_velocity_mps_) / period_s_);
  summary_.path_length_m += (state.position_m - prev_position_m_).norm();
  summary_.end_m = state.position_m;
  summary_.closest_goal_m = std::min(summary_.closest_goal_m, (state.position_m - summary_.goal_m).norm());
  summary_.steps = info.step;
  summary_.outcome = info.outcome;
  summary_.collisions += info.collided ? 1 : 0;
  summary_.reward.goal += info.reward.goal;
  summary_.reward.collision += info.reward.collision;
  summary_.reward.stability += info.reward.stability;
  summary_.reward.smoothness += info.reward.smoothness;
  summary_.reward.progress += info.reward.progress;
  prev_position_m_ = state.position_m;
  prev_velocity_mps_ = v;
}

}  // namespace uav_sim
