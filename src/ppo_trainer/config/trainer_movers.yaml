# ppo_trainer: the second phase of the shipped dual (docs/training.md, "Movers"): a file from the
# middle of a static run (trainer.yaml, layouts 0-5; version 700 at 1.49M steps) fine-tuned on
# layouts 0-11 while the movers speed up stage by stage. Used as
#   make train INIT_WEIGHTS=<run>/weights/policy_000700.uavw LAYOUTS=0-11 STEPS=1500000 \
#     TRAINER_CONFIG=src/ppo_trainer/config/trainer_movers.yaml
# Only what differs from trainer.yaml is here (`base`: read first, these keys replace its own,
# ppo: and curriculum: key by key). Every key is a field of ppo_trainer.trainer.TrainerConfig.
base: trainer.yaml
obs_version: 3           # the phase-1 file's: trainer.yaml's v3 (4 for a file of trainer_generated.yaml)

ppo:
  learning_rate: 0.00015  # the annealed rate of the static run at version 700: no first-update shock (probes Y0, Z2)

curriculum:
  mover_speed_mps: [0.25, 0.5, 0.75, 1.0]  # m/s; the simulator's own is 1.0
  advance_success: 0.75   # over layouts 0-11: 0.5 is met by the static half alone (probe Z2)
