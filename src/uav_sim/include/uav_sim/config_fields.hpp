// The one list of SimConfig's numeric parameters and their names ("vehicle/mass_kg", as in
// uav_sim.yaml), for parameter adapters (uav_sim_node reads them from ROS parameters,
// rollout_worker from YAML/flags). visit(name, field) is called with double&, int& or uint32_t&;
// int fields must be >= 0 and uint32_t fields >= 1. Non-numeric fields (lidar.caster) are read
// apart by each adapter.
#pragma once

#include "uav_sim/config.hpp"

namespace uav_sim {

template <typename Visitor>
void forEachConfigField(SimConfig& c, Visitor&& visit) {
  visit("physics_rate_hz", c.physics_rate_hz);
  visit("control_rate_hz", c.control_rate_hz);

  VehicleParams& v = c.vehicle;
  visit("vehicle/mass_kg", v.mass_kg);
  visit("vehicle/ixx_kgm2", v.ixx_kgm2);
  visit("vehicle/iyy_kgm2", v.iyy_kgm2);
  visit("vehicle/izz_kgm2", v.izz_kgm2);
  visit("vehicle/arm_length_m", v.arm_length_m);
  visit("vehicle/thrust_coeff", v.thrust_coeff);
  visit("vehicle/moment_coeff", v.moment_coeff);
  visit("vehicle/motor_tau_s", v.motor_tau_s);
  visit("vehicle/rotor_speed_min_radps", v.rotor_speed_min_radps);
  visit("vehicle/rotor_speed_max_radps", v.rotor_speed_max_radps);
  visit("vehicle/linear_drag_coeff", v.linear_drag_coeff);
  visit("vehicle/collision_radius_m", v.collision_radius_m);

  ControllerParams& k = c.controller;
  visit("controller/xy_vel_max_mps", k.xy_vel_max_mps);
  visit("controller/z_vel_max_up_mps", k.z_vel_max_up_mps);
  visit("controller/z_vel_max_down_mps", k.z_vel_max_down_mps);
  visit("controller/yaw_rate_max_radps", k.yaw_rate_max_radps);
  visit("controller/tilt_max_rad", k.tilt_max_rad);
  visit("controller/action_vx_max_mps", k.action_vx_max_mps);
  visit("controller/action_vy_max_mps", k.action_vy_max_mps);
  visit("controller/action_vz_max_mps", k.action_vz_max_mps);
  visit("controller/action_yaw_rate_max_radps", k.action_yaw_rate_max_radps);
  visit("controller/absurd_setpoint_limit", k.absurd_setpoint_limit);
  visit("controller/setpoint_timeout_s", k.setpoint_timeout_s);

  ControllerGains& g = c.controller.gains;
  visit("controller/gains/pos_xy_p", g.pos_xy_p);
  visit("controller/gains/pos_z_p", g.pos_z_p);
  visit("controller/gains/vel_xy_p", g.vel_xy_p);
  visit("controller/gains/vel_xy_i", g.vel_xy_i);
  visit("controller/gains/vel_xy_d", g.vel_xy_d);
  visit("controller/gains/vel_z_p", g.vel_z_p);
  visit("controller/gains/vel_z_i", g.vel_z_i);
  visit("controller/gains/vel_z_d", g.vel_z_d);
  visit("controller/gains/vel_integral_limit_mps2", g.vel_integral_limit_mps2);
  visit("controller/gains/att_roll_pitch_p", g.att_roll_pitch_p);
  visit("controller/gains/att_yaw_p", g.att_yaw_p);
  visit("controller/gains/rate_roll_pitch_max_radps", g.rate_roll_pitch_max_radps);
  visit("controller/gains/rate_yaw_max_radps", g.rate_yaw_max_radps);
  visit("controller/gains/rate_roll_pitch_p", g.rate_roll_pitch_p);
  visit("controller/gains/rate_roll_pitch_i", g.rate_roll_pitch_i);
  visit("controller/gains/rate_roll_pitch_d", g.rate_roll_pitch_d);
  visit("controller/gains/rate_yaw_p", g.rate_yaw_p);
  visit("controller/gains/rate_yaw_i", g.rate_yaw_i);
  visit("controller/gains/rate_integral_limit_radps2", g.rate_integral_limit_radps2);
  visit("controller/gains/accel_filter_tau_s", g.accel_filter_tau_s);

  LidarParams& l = c.lidar;
  visit("lidar/range_min_m", l.range_min_m);
  visit("lidar/range_max_m", l.range_max_m);
  visit("lidar/noise_sd_m", l.noise_sd_m);

  RewardParams& r = c.reward;
  visit("reward/goal_reward", r.goal_reward);
  visit("reward/goal_radius_m", r.goal_radius_m);
  visit("reward/collision_penalty", r.collision_penalty);
  visit("reward/crash_penalty", r.crash_penalty);
  visit("reward/stability_coeff", r.stability_coeff);
  visit("reward/smoothness_coeff", r.smoothness_coeff);
  visit("reward/progress_coeff", r.progress_coeff);
  visit("reward/progress_mode", r.progress_mode);
  visit("reward/progress_lateral_weight", r.progress_lateral_weight);
  visit("reward/gamma", r.gamma);
  visit("reward/progress_time_cost", r.progress_time_cost);
  visit("reward/altitude_cost", r.altitude_cost);
  visit("reward/lateral_cost", r.lateral_cost);
  visit("reward/goal_shaping_coeff", r.goal_shaping_coeff);
  visit("reward/goal_shaping_width_m", r.goal_shaping_width_m);
  visit("reward/clearance_cost", r.clearance_cost);
  visit("reward/clearance_m", r.clearance_m);
  visit("reward/crash_contact_s", r.crash_contact_s);
  visit("reward/crash_tilt_rad", r.crash_tilt_rad);
  visit("reward/t_max_steps", r.t_max_steps);

  WorldParams& w = c.world;
  visit("world/length_m", w.length_m);
  visit("world/width_m", w.width_m);
  visit("world/height_m", w.height_m);
  visit("world/start_x_m", w.start_x_m);
  visit("world/goal_x_m", w.goal_x_m);
  visit("world/start_altitude_m", w.start_altitude_m);
  visit("world/obstacle_density_per_m2", w.obstacle_density_per_m2);
  visit("world/moving_obstacle_count", w.moving_obstacle_count);
  visit("world/moving_obstacle_speed_mps", w.moving_obstacle_speed_mps);
  visit("world/goal_jitter_x_m", w.goal_jitter_x_m);
  visit("world/goal_jitter_z_m", w.goal_jitter_z_m);
  visit("world/random_start_fraction", w.random_start_fraction);
}

}  // namespace uav_sim
