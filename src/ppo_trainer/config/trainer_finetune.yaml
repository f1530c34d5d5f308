# PPO fine-tune of a DAgger file (docs/training.md, "Contacts with movers", probe P: 400k steps from
# the shipped file gained nothing on two seeds; not part of the recipe), e.g.:
#   INIT_WEIGHTS=src/dual_memory_policy/weights/dual_gate.uavw LAYOUTS="<dagger_recipe.yaml's list>" \
#   TRAINER_CONFIG=src/ppo_trainer/config/trainer_finetune.yaml STEPS=400000 bash scripts/train.sh
base: trainer_generated.yaml
total_steps: 400000
ppo:
  learning_rate: 0.0001    # annealed from here: the rate of the movers fine-tunes without a first-update shock
  critic_warmup_updates: 5 # the cloned file's value head was never fitted to the features DAgger left
