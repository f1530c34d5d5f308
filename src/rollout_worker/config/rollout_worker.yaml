# rollout_worker parameters (src/rollout_worker/src/params.hpp). Command-line flags override
# them: --name=value, nested names joined by dots (--sim.world.length_m=12). Unknown keys are
# errors. `rollout_worker --help` lists every name.
producer_id: 1           # distinct for every worker that feeds one trainer
num_envs: 16             # environments stepped together in one thread
layouts: [0, 1, 2, 3, 4, 5]   # uav_sim layout ids (0..5 static, 6..11 dynamic); "0-5" works too
seed: 1                  # simulator seeds and the action sampler derive from it and producer_id
steps_per_chunk: 32      # <= 32: one rollout_chunk per datagram
lcm_url: "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
channel_prefix: UAVNAV_  # channels <prefix>ROLLOUT (chunks) and <prefix>POLICY (announces)
key_file: config/lcm_hmac.key   # HMAC key shared with the trainer (scripts/setup.sh makes it)
weights_transport: file  # file: read the announced path; blob: the trainer's pieces on <prefix>BLOB (another host; trainer send_blob: true)
status_period_s: 10.0    # a status line on stderr this often

# Simulator (uav_sim::SimConfig), names as in src/uav_sim/config/uav_sim.yaml; defaults are the
# simulator's. Every numeric field is settable (`rollout_worker --help` lists them), e.g.
# controller.action_vy_max_mps; a weight file whose action limits differ from the simulator's
# is refused.
sim:
  physics_rate_hz: 400.0
  control_rate_hz: 20.0
  world:
    length_m: 30.0
    width_m: 4.0
    height_m: 5.0
    start_x_m: 1.5
    goal_x_m: 28.5
    start_altitude_m: 1.5
    obstacle_density_per_m2: 0.05
  reward:
    t_max_steps: 600
    progress_time_cost: 0.5   # per step: stalling is no longer free (docs/training.md)
    altitude_cost: 1.0        # per step and metre of height error: holds the goal's altitude (docs/training.md)
    progress_mode: 2          # progress on |dx| + 3 |(dy, dz)|: sideways and height errors cost 3x (probe M1)
    progress_lateral_weight: 3.0
