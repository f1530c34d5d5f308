# uav_sim_node parameters (private, loaded by launch/sim.launch with <rosparam>). SI units.
# Values equal the defaults of include/uav_sim/config.hpp (checked by test/param_adapter.test);
# a parameter left out keeps that default. Angles in radians.

# --- node -------------------------------------------------------------------------------------
mode: realtime          # realtime: 20 Hz wall-clock timer; lockstep: one step per answered scan, publishes /clock
layouts: [0]            # episodes cycle through these layout ids (0..5 static, 6..11 dynamic, >= 100 unseen)
seed: 1                 # first seed of the node's sequence (seed, seed + 1, ...); >= 1
auto_reset: true        # the control step after an episode's end starts the next episode
# frame_prefix: uav0    # default: the node's namespace without the leading slash
# vehicles: [uav0, uav1] # several vehicles in this process (lockstep: one shared clock); default one
status_period_s: 10.0   # wall-clock period of the counters log line
viz:                    # rviz topics viz/scene (latched, per episode), viz/movers, viz/path (docs/ros_api.md)
  enabled: true
  max_rate_hz: 20.0     # wall-clock cap of viz/movers and viz/path (realtime: every step; lockstep: a sample)

# --- simulator core (uav_sim::SimConfig) ---------------------------------------------------------
physics_rate_hz: 400.0
control_rate_hz: 20.0   # one control step = physics_rate_hz / control_rate_hz substeps

vehicle:                # ~1.5 kg iris-class X quadrotor
  mass_kg: 1.5
  ixx_kgm2: 0.029
  iyy_kgm2: 0.029
  izz_kgm2: 0.055
  arm_length_m: 0.25
  thrust_coeff: 5.84e-6         # thrust = k_f * w^2 [N/(rad/s)^2]
  moment_coeff: 0.06            # yaw torque = moment_coeff * thrust [m]
  motor_tau_s: 0.03
  rotor_speed_min_radps: 100.0
  rotor_speed_max_radps: 1100.0
  linear_drag_coeff: 0.25       # body drag force = -c * v [N/(m/s)]
  collision_radius_m: 0.3

controller:             # PX4-like cascade; PX4 MPC_* limits, then the tighter action limits
  xy_vel_max_mps: 12.0
  z_vel_max_up_mps: 3.0
  z_vel_max_down_mps: 1.5
  yaw_rate_max_radps: 1.0471975511965976   # 60 deg/s
  tilt_max_rad: 0.7853981633974483         # 45 deg
  action_vx_max_mps: 3.0
  action_vy_max_mps: 1.0
  action_vz_max_mps: 1.0
  action_yaw_rate_max_radps: 1.0
  absurd_setpoint_limit: 100.0  # a component beyond this rejects the whole setpoint
  setpoint_timeout_s: 0.5       # no valid setpoint this long -> hold position
  gains:                        # PX4 defaults (MPC_*, MC_*); rate loop as angular accel per rad/s
    pos_xy_p: 0.95
    pos_z_p: 1.0
    vel_xy_p: 1.8
    vel_xy_i: 0.4
    vel_xy_d: 0.2
    vel_z_p: 4.0
    vel_z_i: 2.0
    vel_z_d: 0.0
    vel_integral_limit_mps2: 3.0
    att_roll_pitch_p: 6.5
    att_yaw_p: 2.8
    rate_roll_pitch_max_radps: 3.839724354387525   # 220 deg/s, MC_ROLLRATE_MAX
    rate_yaw_max_radps: 3.490658503988659          # 200 deg/s, MC_YAWRATE_MAX
    rate_roll_pitch_p: 20.0
    rate_roll_pitch_i: 10.0
    rate_roll_pitch_d: 0.2
    rate_yaw_p: 10.0
    rate_yaw_i: 5.0
    rate_integral_limit_radps2: 20.0
    accel_filter_tau_s: 0.02

lidar:
  range_min_m: 0.06
  range_max_m: 5.0
  noise_sd_m: 0.01
  caster: analytic              # analytic (fast) or ode_rays (ODE ray geoms); they agree beam by beam

reward:                 # DESIGN 4.4
  goal_reward: 1000.0
  goal_radius_m: 0.3
  collision_penalty: -200.0     # per contact event
  crash_penalty: -200.0         # crash or out of bounds
  stability_coeff: 1.0
  smoothness_coeff: 0.1
  progress_coeff: 10.0
  progress_mode: 0              # 0: k(d_{t-1} - d_t); 1: potential shaping k(d_{t-1} - gamma d_t), d = 0 at terminals;
                                # 2: k(d_{t-1} - d_t), d = |dx| + progress_lateral_weight |(dy, dz)|
  progress_lateral_weight: 3.0  # progress_mode 2 only
  gamma: 0.99                   # progress_mode 1 only
  progress_time_cost: 0.0       # per control step, charged in the progress term
  altitude_cost: 0.0            # per control step and metre of |z - z_goal|, in the progress term
  lateral_cost: 0.0             # per control step and metre of |y - y_goal|, in the progress term
  goal_shaping_coeff: 0.0       # near-goal potential c exp(-(d/w)^2), its difference in the progress term
  goal_shaping_width_m: 0.5     # w of that potential
  clearance_cost: 0.0           # per control step and metre the nearest lidar return is inside clearance_m, in the collision term
  clearance_m: 1.0              # from the lidar's centre (collision radius 0.3 m)
  crash_contact_s: 0.5
  crash_tilt_rad: 1.0471975511965976       # 60 deg
  t_max_steps: 600

world:                  # corridor along +x from x = 0, y in [-width/2, width/2]
  length_m: 30.0
  width_m: 4.0
  height_m: 5.0
  start_x_m: 1.5
  goal_x_m: 28.5
  start_altitude_m: 1.5
  obstacle_density_per_m2: 0.05
  moving_obstacle_count: 6
  moving_obstacle_speed_mps: 1.0
  goal_jitter_x_m: 0.0        # training only: goal x drawn in goal_x_m +- this (<= 1 m)
  goal_jitter_z_m: 0.0        # training only: goal z drawn in start_altitude_m +- this
  random_start_fraction: 0.0  # training only: share of episodes starting at a random clear point
