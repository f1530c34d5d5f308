// Simulator parameters with their defaults (SI units). The ROS node fills these from
// config/uav_sim.yaml; the core never reads files or parameters itself.
#pragma once

#include <cmath>
#include <cstdint>

namespace uav_sim {

// ~1.5 kg iris-class X-frame quadrotor.
struct VehicleParams {
  double mass_kg = 1.5;
  double ixx_kgm2 = 0.029;
  double iyy_kgm2 = 0.029;
  double izz_kgm2 = 0.055;
  double arm_length_m = 0.25;
  double thrust_coeff = 5.84e-6;     // k_f: thrust = k_f * w^2 [N/(rad/s)^2]
  double moment_coeff = 0.06;        // k_m / k_f: yaw torque = moment_coeff * thrust [m]
  double motor_tau_s = 0.03;         // first-order motor lag
  double rotor_speed_min_radps = 100.0;
  double rotor_speed_max_radps = 1100.0;
  double linear_drag_coeff = 0.25;   // body drag force = -c * v [N/(m/s)]
  double collision_radius_m = 0.3;   // sphere collision shape
};

// Gains of the cascade (SI: accelerations in m/s^2 per m/s, rates in rad/s per rad). Position,
// velocity and attitude gains are PX4's defaults (MPC_XY_P, MPC_XY_VEL_*_ACC, MPC_Z_VEL_*_ACC,
// MC_*_P); the rate loop is expressed as angular acceleration per rad/s error, scaled by inertia.
struct ControllerGains {
  double pos_xy_p = 0.95;
  double pos_z_p = 1.0;
  double vel_xy_p = 1.8;
  double vel_xy_i = 0.4;
  double vel_xy_d = 0.2;
  double vel_z_p = 4.0;
  double vel_z_i = 2.0;
  double vel_z_d = 0.0;
  double vel_integral_limit_mps2 = 3.0;   // |integral term| per axis
  double att_roll_pitch_p = 6.5;
  double att_yaw_p = 2.8;
  double rate_roll_pitch_max_radps = 220.0 * M_PI / 180.0;  // MC_ROLLRATE_MAX
  double rate_yaw_max_radps = 200.0 * M_PI / 180.0;         // MC_YAWRATE_MAX
  double rate_roll_pitch_p = 20.0;
  double rate_roll_pitch_i = 10.0;
  double rate_roll_pitch_d = 0.2;
  double rate_yaw_p = 10.0;
  double rate_yaw_i = 5.0;
  double rate_integral_limit_radps2 = 20.0;
  double accel_filter_tau_s = 0.02;       // low-pass on the velocity derivative (D term)
};

// PX4-like cascaded controller; limits default to PX4's MPC_* parameters, then clipped by the
// tighter action limits (DESIGN 4.3).
struct ControllerParams {
  ControllerGains gains;
  double xy_vel_max_mps = 12.0;        // MPC_XY_VEL_MAX
  double z_vel_max_up_mps = 3.0;       // MPC_Z_VEL_MAX_UP
  double z_vel_max_down_mps = 1.5;     // MPC_Z_VEL_MAX_DN
  double yaw_rate_max_radps = 60.0 * M_PI / 180.0;  // MPC_YAWRAUTO_MAX
  double tilt_max_rad = 45.0 * M_PI / 180.0;
  // Action limits of DESIGN 4.3 (|setpoint| is clipped to these).
  double action_vx_max_mps = 3.0;
  double action_vy_max_mps = 1.0;
  double action_vz_max_mps = 1.0;
  double action_yaw_rate_max_radps = 1.0;
  // A setpoint component beyond this magnitude is absurd and the whole setpoint is rejected.
  double absurd_setpoint_limit = 100.0;
  double setpoint_timeout_s = 0.5;     // no valid setpoint for this long -> hold position
};

// Both casters see the same ODE geoms and agree beam by beam (test_lidar); the analytic one is
// faster (docs/simulator.md has the numbers).
enum class LidarCaster { kAnalytic, kOdeRays };

struct LidarParams {
  double range_min_m = 0.06;
  double range_max_m = 5.0;
  double noise_sd_m = 0.01;
  LidarCaster caster = LidarCaster::kAnalytic;
};

// DESIGN 4.4 coefficients.
struct RewardParams {
  double goal_reward = 1000.0;
  double goal_radius_m = 0.3;
  double collision_penalty = -200.0;   // per contact event
  double crash_penalty = -200.0;       // crash or out of bounds, once (the floor is no contact event)
  double stability_coeff = 1.0;        // lambda_s * (roll^2 + pitch^2)
  double smoothness_coeff = 0.1;       // lambda_v * |v_t - v_{t-1}|
  double progress_coeff = 10.0;        // k
  // progress_mode 0 (default): k * (d_{t-1} - d_t), the real distance at terminal states too.
  // progress_mode 1: DESIGN 4.4's potential-based shaping k * (d_{t-1} - gamma * d_t) with d = 0
  // at terminal states. It is policy-invariant, so with an accurate critic it adds no signal,
  // and it pays k * d_{t-1} for any termination (a crash far from the goal nets +k*d - 200):
  // trained on the static layouts it taught nothing (docs/training.md).
  // progress_mode 2: k * (d_{t-1} - d_t) with the corridor distance
  // d = |dx| + progress_lateral_weight * |(dy, dz)|: a sideways or height error costs the same
  // anywhere in the corridor, where the 3-D distance feels it only in the last metres (its share
  // is lat^2 / 2d), so flying towards the goal's line pays from the start (docs/training.md).
  int progress_mode = 0;
  double progress_lateral_weight = 3.0;  // used by progress_mode 2 only
  double gamma = 0.99;                 // used by progress_mode 1 only
  // A cost per control step, charged in the progress term (progress is "distance gained minus
  // time spent"): without it hovering costs nothing, and with truncation bootstrapped a policy
  // that stalls in front of an obstacle or the goal loses nothing (docs/training.md).
  double progress_time_cost = 0.0;
  // A cost per control step and metre of altitude error |z - z_goal|, charged in the progress
  // term. The obstacles span floor to roof, so height never helps to pass them, and the 3-D
  // distance sees a height error only in the last metres (its z share is dz^2 / 2d): without
  // this, nothing holds the altitude and policies leave through the roof or pass over the goal.
  double altitude_cost = 0.0;
  // The same per metre of sideways error |y - y_goal| (the goal's y is jittered per episode).
  double lateral_cost = 0.0;
  // Near-goal shaping, added to the progress term as the potential difference
  // c * (exp(-(d_t / w)^2) - exp(-(d_{t-1} / w)^2)), d as progressDistance measures it. The
  // linear term pays 10 per metre everywhere, so the last half metre into the goal sphere pays
  // 5 against the noise of the whole return, and policies hover 0.3-0.6 m from the goal
  // (docs/training.md); this pays c for that last stretch and telescopes like the linear term.
  double goal_shaping_coeff = 0.0;
  double goal_shaping_width_m = 0.5;
  // A cost per control step and metre by which the nearest lidar return (true range, any
  // beam) is inside clearance_m, charged in the collision term. The -200 of a contact event
  // says nothing until the contact; this says "too close" on every step before it, from what
  // the policy itself sees, so keeping clear of an obstacle pays on any layout (docs/training.md).
  double clearance_cost = 0.0;
  double clearance_m = 1.0;  // from the lidar's centre; the vehicle's collision radius is 0.3 m
  double crash_contact_s = 0.5;        // continuous contact this long -> crash
  double crash_tilt_rad = 60.0 * M_PI / 180.0;
  uint32_t t_max_steps = 600;
};

struct WorldParams {
  double length_m = 30.0;
  double width_m = 4.0;
  double height_m = 5.0;
  double start_x_m = 1.5;
  double goal_x_m = 28.5;
  double start_altitude_m = 1.5;
  double obstacle_density_per_m2 = 0.05;   // static obstacles per m^2 of floor
  int moving_obstacle_count = 6;           // dynamic layouts
  double moving_obstacle_speed_mps = 1.0;  // dynamic layouts
  // Training-distribution options (0 = off, the task). The goal's x and z are drawn per episode
  // from goal_x_m +- goal_jitter_x_m and start_altitude_m +- goal_jitter_z_m, so that a policy
  // cannot find the goal's x and height from the lidar and altimeter alone.
  double goal_jitter_x_m = 0.0;  // <= kClearZone_m - 0.5: the goal stays in the clear zone
  double goal_jitter_z_m = 0.0;
  // This fraction of episodes starts at a random clear point between the start and the goal
  // instead of at start_x_m (a reverse curriculum: the last metres are practised from the start).
  double random_start_fraction = 0.0;
};

struct SimConfig {
  double physics_rate_hz = 400.0;
  double control_rate_hz = 20.0;   // one step() = physics_rate_hz / control_rate_hz substeps
  VehicleParams vehicle;
  ControllerParams controller;
  LidarParams lidar;
  RewardParams reward;
  WorldParams world;
};

}  // namespace uav_sim
