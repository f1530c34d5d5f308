// Per-episode evaluation metrics (DESIGN 7, docs/evaluation.md), accumulated from the simulator
// state after every control step: outcome, end position, raw return and its terms, collision
// events, flown path length, path efficiency, the paper's smoothness (eq. 19) and the closest
// approach to the goal (how far a miss missed). ROS-free;
// the rollout worker keeps one per environment and writes its summary as a CSV row.
#pragma once

#include "uav_sim/types.hpp"

#include <Eigen/Core>

#include <cstdint>

namespace uav_sim {

struct EpisodeSummary {
  int layout_id = 0;
  uint64_t seed = 0;
  EpisodeOutcome outcome = EpisodeOutcome::kNone;  // kNone while the episode goes on
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_m = Eigen::Vector3d::Zero();  // position after the last step
  uint32_t steps = 0;
  RewardTerms reward;        // raw sums over the episode
  int collisions = 0;        // collision events
  double path_length_m = 0.0;
  double smoothness_per_m = 0.0;  // sum of per-step curvature (eq. 19), see below
  double closest_goal_m = 0.0;    // smallest vehicle-goal distance (3-D) at any step, the start included

  // Straight-line start-goal distance / flown path length for a success, NaN otherwise. The
  // flight ends within the goal radius, so a straight flight scores up to d / (d - radius).
  double pathEfficiency() const;
};

class EpisodeMetrics {
 public:
  // Planar speeds below this leave a step's curvature out: eq. 19 divides by |v|^3 and a
  // hovering vehicle has no direction of travel to bend.
  static constexpr double kMinCurvatureSpeed_mps = 0.1;

  // Starts an episode at state (the vehicle after reset); control_period_s is the step length.
  void begin(const EpisodeStart& start, const VehicleState& state, double control_period_s);
  // After each control step: info is that step's StepInfo, state the vehicle after it.
  void addStep(const StepInfo& info, const VehicleState& state);
  const EpisodeSummary& summary() const { return summary_; }

  // Eq. 19 for one step: |x'y'' - y'x''| / (x'^2 + y'^2)^(3/2) with x', y' the planar world
  // velocity and x'', y'' its backward difference over the control period; 0 below
  // kMinCurvatureSpeed_mps.
  static double curvature_per_m(const Eigen::Vector2d& velocity_mps, const Eigen::Vector2d& accel_mps2);

 private:
  EpisodeSummary summary_;
  double period_s_ = 0.05;
  Eigen::Vector3d prev_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d prev_velocity_mps_ = Eigen::Vector2d::Zero();
};

}  // namespace uav_sim
