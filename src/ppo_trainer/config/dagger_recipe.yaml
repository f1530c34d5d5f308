# ppo_trainer.dagger: the imitation phase of the shipped recipe (docs/training.md, "The recipe"):
# DAgger from the privileged oracle, started from the PPO file of the static phase. Used as
#   python -m ppo_trainer.dagger --run RUN --config src/ppo_trainer/config/dagger_recipe.yaml --init PPO.uavw
# Keys are the command's options; a flag given on the command line wins over this file.
iterations: 30            # an upper bound: the step budget ends the run first (~9 iterations)
shares: [1, 0.5, 0]       # two demonstration iterations (the oracle flies all, then half), then the student alone
episodes: 384             # per iteration, on the training layouts with movers in half of them
layouts: "0-11,200-399"
epochs: [3, 3, 3, 3, 2]   # cloning epochs per iteration over all labels so far (the data grows ~130k steps per iteration)
batch: 4                  # episodes per gradient step
lr: 0.0003
decision-weight: 10       # a step weighs 1 + 10 |label - velocity|^2: the oracle's choices, not its steady motion (probe BW)
loss: absolute            # the median of split labels, not their mean (probe L1: +8 to +15 points with movers, two seeds)
step-budget: 3000000      # environment steps in all, the PPO file's included
