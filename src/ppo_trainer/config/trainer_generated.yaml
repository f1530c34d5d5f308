# ppo_trainer: observation v4 (log-range lidar) on layouts 0-5 and 100 generated static layouts,
# 8,192 steps per update (docs/training.md, probes AK, AM): the recipe whose policies fly the unseen
# layouts best (85 / 82 % over 192 episodes, two seeds). Used as
#   make train LAYOUTS="0-5,$(seq -s, 200 2 398)" TRAINER_CONFIG=src/ppo_trainer/config/trainer_generated.yaml
# Only what differs from trainer.yaml is here (`base`: read first, these keys replace its own,
# ppo: and curriculum: key by key). Every key is a field of ppo_trainer.trainer.TrainerConfig.
base: trainer.yaml
obs_version: 4           # lidar as log range (probe AM)
steps_per_update: 8192   # the 106 layouts learn at this batch and hover at 2,048 (probes AF, AK)
snapshot_every: 12       # about every 100k steps: make select picks among them (docs/training.md)

ppo:
  seqs_per_minibatch: 16   # 16 x 128 = 2,048 steps per gradient step, still 4 per epoch (probe AI)
