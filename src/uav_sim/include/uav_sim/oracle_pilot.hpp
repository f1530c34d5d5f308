// A privileged scripted pilot ("oracle"): it reads the simulator's ground truth (vehicle state,
// the layout's static obstacles, the movers' positions and their bounce rule) and every control
// step scores a few thousand two-part plans over a short horizon against the movers' exact
// future, with a linear model of the vehicle's velocity response fitted at construction.
// It answers with the setpoint a policy would give (base_stabilized, within the action limits),
// so it can label states for imitation learning. docs/training.md ("A privileged scripted pilot").
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/simulator.hpp"

#include <array>
#include <limits>
#include <memory>

namespace uav_sim {

struct OracleParams {
  double horizon_s = 3.0;          // plan length
  // Plan set: part 1 lasts one of these (s), then part 2 runs to the horizon's end.
  std::array<double, 3> split_s{0.5, 1.0, 1.5};
  // Constant-velocity commands: a grid of n_vx x n_vy over [-limit, limit] per axis.
  int n_vx = 9;
  int n_vy = 9;
  // Path-following commands (the grid path to the goal) at these fractions of the vx limit.
  std::array<double, 4> path_speed_fraction{0.33, 0.5, 0.75, 1.0};
  // The part-2 commands are every path-following command, stop, and the constant velocities on
  // a coarser grid of n2_vx x n2_vy.
  int n2_vx = 5;
  int n2_vy = 3;
  // Clearances (m, beyond touching: vehicle radius + obstacle radius). Inside `hard` a plan is
  // taken as a contact; between hard and soft it pays soft_cost per step and metre.
  double static_hard_m = 0.06;
  double static_soft_m = 0.15;
  double mover_hard_m = 0.15;
  double mover_soft_m = 0.35;
  // The grid path keeps this far from static obstacles beyond the vehicle's radius when it can.
  double path_margin_m = 0.12;
  double grid_cell_m = 0.05;
  // Costs: per metre of remaining path to the goal at the plan's end; per step inside a hard
  // clearance (up to twice that for the first steps and for deep ones); the soft clearance terms
  // (per second and metre).
  double goal_distance_cost = 10.0;
  double contact_cost = 200.0;
  double static_soft_cost = 30.0;
  double mover_soft_cost = 60.0;
  // Ending a plan inside a lane a mover sweeps within lane_lookahead_s after the horizon costs
  // up to lane_cost (the sooner it arrives, the more).
  double lane_lookahead_s = 2.0;
  double lane_cost = 200.0;
  double lane_margin_m = 0.15;
  // Reaching the goal pays goal_bonus minus time_cost per second taken.
  double goal_bonus = 500.0;
  double time_cost = 10.0;
  // The goal counts within this radius in the plans (the simulator's is config.reward.goal_radius_m).
  double goal_radius_margin_m = 0.1;
  // Altitude and yaw hold (P gains, per second).
  double z_gain = 1.5;
  double yaw_gain = 2.0;
  // Consistency with the previous step (the same episode's last act()): a plan whose first
  // command differs from the setpoint chosen then by dv (world-frame horizontal) pays
  // switch_cost * |du|^2 with du = dv / limit per axis (the label's units: per (m/s)^2 on vy with
  // its 1 m/s limit, per (3 m/s)^2 on vx with 3), and switch_margin more unless it is the same first command (the same
  // grid velocity or the same path-following speed). Zero on an episode's first step. They make
  // near-equal plans keep the last choice instead of flipping between grid neighbours.
  double switch_cost = 30.0;
  double switch_margin = 0.0;
  // The consistency terms' reference: false, the oracle's own last answer; true, the setpoint
  // flown at the last step as told by flew() (in DAgger, the student's), so that between
  // near-equal plans the label keeps the side the vehicle is already taking. switch_margin and
  // the scoring order still follow the oracle's own last first command.
  bool switch_to_flown = false;
  // The movers the plans avoid: false, every mover from the episode's start (ground truth);
  // true, each one only from the first scan with a return on it (what the policy's lidar can
  // have seen: in range and not hidden), and then for mover_memory_s after its last return.
  bool movers_from_scan = false;
  // With movers_from_scan: how long (s) a mover stays in the plans after the last scan return
  // on it (infinity: for the rest of the episode; 0: only while the current scan sees it).
  double mover_memory_s = std::numeric_limits<double>::infinity();
  // Response-model fit: steps flown on a private simulator at construction.
  int fit_steps = 1600;
};

// A privileged pilot: reads the simulator's ground truth (vehicle state, static obstacles of
// layout(), mover positions and their motion rule) and returns a setpoint. One per vehicle.
class OraclePilot {
 public:
  // limits: the action limits |vx|, |vy|, |vz| [m/s], |yaw rate| [rad/s] (the policy's, e.g. 3,1,1,1).
  OraclePilot(const SimConfig& config, const std::array<double, 4>& limits, const OracleParams& params = {});
  ~OraclePilot();
  OraclePilot(const OraclePilot&) = delete;
  OraclePilot& operator=(const OraclePilot&) = delete;
  OraclePilot(OraclePilot&&) noexcept;
  OraclePilot& operator=(OraclePilot&&) noexcept;

  // Call once after each Simulator::reset (forgets per-episode state such as mover velocity estimates).
  void beginEpisode(const Simulator& sim);
  // The setpoint for the simulator's current state: body-frame (base_stabilized, as the policy's
  // actions are) vx, vy, vz, yaw_rate, each within +-limits. Deterministic: same episode, same answers.
  std::array<double, 4> act(const Simulator& sim);
  // The setpoint flown at this step when it was not act()'s answer (body frame, SI, as act()
  // returns); with params.switch_to_flown the next step's consistency terms measure against
  // it. Call after act() at the same simulator time; otherwise ignored.
  void flew(const Simulator& sim, const std::array<double, 4>& setpoint);

  // Number of plans scored per act() call (for reports).
  int planCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav_sim
