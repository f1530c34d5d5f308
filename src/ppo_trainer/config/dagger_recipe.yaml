# ppo_trainer.dagger: the imitation phase of the shipped recipe (docs/training.md, "The recipe"):
# DAgger from the privileged oracle, started from the PPO file of the static phase. Used as
#   python -m ppo_trainer.dagger --run RUN --config src/ppo_trainer/config/dagger_recipe.yaml --init PPO.uavw
# Keys are the command's options; a flag given on the command line wins over this file.
iterations: 30            # an upper bound: the step budget ends the run first (~9 iterations)
shares: [1, 0.5, 0]       # two demonstration iterations (the oracle flies all, then half), then the student alone
episodes: 384             # per iteration, two workers of 192 (the layout list's length)
# Layouts, one list of 192 (each worker flies its 192 episodes per iteration through it once):
# 0-11 (6-11 with movers), then triples of one static generated id (even, 200-318) and two with
# movers (odd, 201-439): 126 of 192 episodes with movers, not 96 (probe M, docs/training.md:
# +28 and +0 dynamic, +46 and +3 unseen-dynamic successes of 336 on two seeds).
layouts: [0-11,
           200, 201, 203,  202, 205, 207,  204, 209, 211,  206, 213, 215,  208, 217, 219,
           210, 221, 223,  212, 225, 227,  214, 229, 231,  216, 233, 235,  218, 237, 239,
           220, 241, 243,  222, 245, 247,  224, 249, 251,  226, 253, 255,  228, 257, 259,
           230, 261, 263,  232, 265, 267,  234, 269, 271,  236, 273, 275,  238, 277, 279,
           240, 281, 283,  242, 285, 287,  244, 289, 291,  246, 293, 295,  248, 297, 299,
           250, 301, 303,  252, 305, 307,  254, 309, 311,  256, 313, 315,  258, 317, 319,
           260, 321, 323,  262, 325, 327,  264, 329, 331,  266, 333, 335,  268, 337, 339,
           270, 341, 343,  272, 345, 347,  274, 349, 351,  276, 353, 355,  278, 357, 359,
           280, 361, 363,  282, 365, 367,  284, 369, 371,  286, 373, 375,  288, 377, 379,
           290, 381, 383,  292, 385, 387,  294, 389, 391,  296, 393, 395,  298, 397, 399,
           300, 401, 403,  302, 405, 407,  304, 409, 411,  306, 413, 415,  308, 417, 419,
           310, 421, 423,  312, 425, 427,  314, 429, 431,  316, 433, 435,  318, 437, 439]
epochs: [3, 3, 3, 3, 2]   # cloning epochs per iteration over all labels so far (the data grows ~130k steps per iteration)
batch: 4                  # episodes per gradient step
lr: 0.0003
decision-weight: 10       # a step weighs 1 + 10 |label - velocity|^2: the oracle's choices, not its steady motion (probe BW)
loss: absolute            # the median of split labels, not their mean (probe L1: +8 to +15 points with movers, two seeds)
step-budget: 3000000      # environment steps in all, the PPO file's included
