# ppo_trainer: the second phase of the shipped dual (docs/training.md, "Movers"): a file from the
# middle of a static run (trainer.yaml, layouts 0-5; version 700 at 1.49M steps) fine-tuned on
# layouts 0-11 while the movers speed up stage by stage. Used as
#   make train INIT_WEIGHTS=<run>/weights/policy_000700.uavw LAYOUTS=0-11 STEPS=1500000 \
#     TRAINER_CONFIG=src/ppo_trainer/config/trainer_movers.yaml
# Everything else as trainer.yaml.
# Every key is a field of ppo_trainer.trainer.TrainerConfig (unknown keys are an error).
variant: dual            # mlp | lstm | transformer | dual
fusion: null             # dual only: gate (default) | sum | concat
window: 64               # attention window W
t_max: 600
obs_version: 3           # the phase-1 file's: trainer.yaml's v3 (4 for a file of trainer_generated.yaml)
action_limits: [3.0, 1.0, 1.0, 1.0]
log_std_init: [-1.0, -1.0, -1.0, -3.0]  # sigma ~0.37 for vx, vy, vz, 0.05 for the yaw rate (probe T1); clamped below
log_std_min: -5.0
log_std_max: 0.0
state_input_gain: 10.0   # first-layer weights of the 11 non-lidar inputs drawn x this (docs/training.md, probes R1, T1)

steps_per_update: 2048   # rollout length
total_steps: 3000000
max_lag: 0               # chunks from older policy versions are stale (kept as context only)
reward_scale: true       # running std of the discounted return, clipped to +-reward_clip
reward_clip: 20.0        # the return std is ~65-80: a clip at 10 cut the +1000 goal to ~700 (docs/training.md)
obs_norm: false          # inputs are already O(1) (DESIGN 4.2)
seed: 0
update_threads: 1        # torch + OpenBLAS threads during an update; 2 measured 6x slower with another process on the second core (docs/training.md)

ppo:
  gamma: 0.99
  gae_lambda: 0.95
  epochs: 4
  seq_len: 128             # truncated BPTT length, with the stored LSTM state carried over
  seqs_per_minibatch: 4    # 4 x 128 = 512 steps per gradient step, 4 per epoch at 2048
  clip_coef: 0.2
  ent_coef: 0.0            # paper 0.01; with it sigma grew (docs/training.md)
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.00015  # the annealed rate of the static run at version 700: no first-update shock (probes Y0, Z2)
  adam_eps: 1.0e-5
  anneal_lr: true         # linear to 0 at total_steps: the last weights settle (docs/training.md)
  norm_adv: true
  clip_vloss: false

# Success-gated goal-radius curriculum (docs/training.md). One stage: the task's 0.3 m from the
# start. The stages [3, 2, 1, 0.6, 0.3] trained policies that stop where the last large sphere
# began (probe K3 against J1, two seeds: static success 29 / 54 % against 4 / 15 %). A list like
# [3.0, 2.0, 1.0, 0.6, 0.3] shrinks the sphere as training episodes succeed; evaluation always
# flies the full task.
curriculum:
  goal_radius_m: [0.3]
  mover_speed_mps: [0.25, 0.5, 0.75, 1.0]  # m/s; the simulator's own is 1.0
  advance_success: 0.75   # over layouts 0-11: 0.5 is met by the static half alone (probe Z2)
  window_episodes: 100

out_dir: runs/train
checkpoint_every: 1
keep_weight_files: 5
snapshot_every: 50       # these versions are kept too: make select picks among them (docs/training.md)
resume: true

lcm_url: "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
channel_prefix: UAVNAV_
key_file: config/lcm_hmac.key
expected_producers: 1    # quota of the first version: steps_per_update / this (+ margin)
quota_margin: 32
announce_period_s: 1.0
stall_timeout_s: 5.0
quota_grace_s: 0.5
episode_timeout_s: 120.0
max_queue: 8192
progress_bar: true
