# ppo_trainer: the second phase of the dual shipped until the thirteenth session (now
# results/dual_gate_av_s2.uavw; docs/training.md, "The mover count"): a file
# from the middle of a trainer_generated.yaml run (version 240 at 1.99M steps) fine-tuned for 1M
# steps on layouts 0-11 and 200-399 (movers in half the episodes), with two movers per dynamic
# layout and contacts at -50 in training (worker flags; evaluation flies the task). Used as
#   WORKER_ARGS="--sim.world.moving_obstacle_count=2 --sim.reward.collision_penalty=-50 --steps_per_chunk=16" \
#   make train INIT_WEIGHTS=<run>/weights/policy_000240.uavw LAYOUTS="0-11,$(seq -s, 200 1 399)" \
#     STEPS=1000000 TRAINER_CONFIG=src/ppo_trainer/config/trainer_movers_v4.yaml
# Only what differs from trainer_generated.yaml is here (`base`: read first, these keys replace
# its own, ppo: and curriculum: key by key). Every key is a field of ppo_trainer.trainer.TrainerConfig.
base: trainer_generated.yaml
total_steps: 1000000

ppo:
  learning_rate: 0.0001   # the phase-1 run's annealed rate at version 240: no first-update shock (probes Y0, Z2)
