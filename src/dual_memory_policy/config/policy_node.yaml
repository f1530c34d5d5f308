# policy_node parameters (private; launch/policy.launch loads this file with <rosparam> and sets
# weights, mode and enabled from its args). SI units. docs/policy_node.md describes each.

# weights: /path/to/policy.uavw  # required: weight file (docs/weight_format.md); refused -> exit
mode: deterministic       # deterministic: mean action; explore: sampled u (training producers)
enabled: false            # publish nothing until ~enable (std_srvs/SetBool); sim launch files set true
zero_when_disabled: false # true (launch/vehicle.launch): while disabled, zero-velocity setpoints (PX4 needs > 2 Hz for OFFBOARD)
action_scale: 1.0         # (0, 1]: published setpoint = the policy's x this (a safety knob; 1 with stream)
# goal: [28.5, 0.0, 1.5]  # goal in map [m], used when no `episode` topic is published (real vehicle); a `goal` message replaces it
sensor_timeout_s: 0.25    # scan or odometry silent this long (ROS time) -> zero-velocity setpoints at 20 Hz
# frame_prefix: uav0      # default: the node's namespace without the leading slash
seed: 0                   # explore sampler seed; 0 draws one from the OS
diagnostics_period_s: 1.0 # wall-clock period of the /diagnostics status
latency_window: 200       # ticks (10 s at 20 Hz) behind the latency median / p99 / max
overrun_threshold_s: 0.05 # a tick (scan received -> setpoint published) slower than this is an overrun
# Training producer (docs/training_ros.md; launch/train.launch sets these): explore mode only.
stream: false             # stream rollout chunks over LCM, fly the trainer's announced versions, stop at their quotas
# lcm_url: "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"   # default (host-local)
# lcm_channel_prefix: UAVNAV_   # channels <prefix>ROLLOUT (chunks), <prefix>STATUS (producer status) and <prefix>POLICY (announces)
# lcm_key_file: <repo>/config/lcm_hmac.key   # default: the key scripts/setup.sh makes
producer_id: 100          # distinct for every producer of one trainer (rollout workers use 1, 2, ...)
