# Every target does its own set-up (scripts/setup.sh is idempotent and quick when all is there).
.PHONY: setup build test bench fly train recipe imitate eval select clean

setup:
	bash scripts/setup.sh

build: setup
	bash scripts/build.sh

test: build
	bash scripts/run_tests.sh

bench: build
	bash scripts/bench.sh

# `make fly`: the shipped policy in real time (PILOT=scripted: the waypoint pilot); VIZ=1 opens
# rviz, RECORD=1 records a bag under runs/bags/.
EPISODES ?= 4
PILOT ?= policy
fly: build
	PILOT=$(PILOT) EPISODES=$(EPISODES) WEIGHTS="$(WEIGHTS)" VIZ="$(VIZ)" RECORD="$(RECORD)" bash scripts/fly.sh

# Fast-path training (scripts/train.sh): trainer + WORKERS rollout workers of ENVS corridors each;
# SEED, RUN_DIR, TRAINER_CONFIG, INIT_WEIGHTS as scripts/train.sh describes.
VARIANT ?= dual
STEPS ?= 3000000
WORKERS ?= 2
ENVS ?= 8
LAYOUTS ?= 0-5
train: build
	VARIANT=$(VARIANT) STEPS=$(STEPS) WORKERS=$(WORKERS) ENVS=$(ENVS) LAYOUTS=$(LAYOUTS) INIT_WEIGHTS="$(INIT_WEIGHTS)" TRAINER_CONFIG="$(TRAINER_CONFIG)" bash scripts/train.sh

# The whole recipe (scripts/recipe.sh, docs/training.md "The recipe"): PPO on the static layouts,
# then DAgger from the privileged oracle, 3M environment steps in all.
#   make recipe [VARIANT=dual] [SEED=2] [RUN_DIR=runs/recipe_s2] [PPO_STEPS=1200000]
recipe: build
	VARIANT=$(VARIANT) SEED="$(or $(SEED),2)" RUN_DIR="$(RUN_DIR)" PPO_STEPS="$(PPO_STEPS)" bash scripts/recipe.sh

# Imitation (docs/imitation.md): DAgger from the privileged oracle into RUN_DIR (default
# runs/dagger), the student VARIANT or INIT_WEIGHTS; DAGGER_ARGS passes further flags, e.g.
#   make imitate INIT_WEIGHTS=src/dual_memory_policy/weights/dual_gate.uavw DAGGER_ARGS="--noise 0.3"
imitate: build
	bash -c 'source scripts/env.sh && "$${PYTHON}" -m ppo_trainer.dagger --run "$(or $(RUN_DIR),runs/dagger)" --variant $(VARIANT) $(if $(INIT_WEIGHTS),--init "$(INIT_WEIGHTS)") $(DAGGER_ARGS)'

# Evaluation (scripts/eval.sh, docs/evaluation.md): the weight file flown deterministically on
# fixed episodes; per-episode CSV rows and a summary with 95 % bootstrap intervals.
#   make eval WEIGHTS=FILE [SET=static|unseen|dynamic|unseen-dynamic|all] [EPISODES=50] [SEED=1] [OUT=dir]
# EPISODES defaults to 50 here (fly's 4 is not meant).
SET ?= all
EVAL_EPISODES = $(if $(filter file,$(origin EPISODES)),50,$(EPISODES))
eval:
	@test -n "$(WEIGHTS)" || { echo "make eval: WEIGHTS=FILE is required (a .uavw weight file), e.g. make eval WEIGHTS=results/policy.uavw SET=static" >&2; exit 2; }
	@$(MAKE) --no-print-directory build
	WEIGHTS="$(WEIGHTS)" SET="$(SET)" EPISODES="$(EVAL_EPISODES)" SEED="$(SEED)" OUT="$(OUT)" bash scripts/eval.sh

# Weight selection (docs/training.md): every file a run kept, flown on validation episodes
# (static, 48, seed 3: not the reported seed); the best is copied to RUN/weights/policy_selected.uavw.
#   make select RUN=runs/train [SELECT_SETS="static dynamic"]
SELECT_SETS ?= static
select:
	@test -n "$(RUN)" || { echo "make select: RUN=DIR is required (a make train run directory), e.g. make select RUN=runs/train" >&2; exit 2; }
	@$(MAKE) --no-print-directory build
	bash -c 'source scripts/env.sh && "$${PYTHON}" -m ppo_trainer.select_weights --run "$(RUN)" $(foreach s,$(SELECT_SETS),--set $(s))'

clean:
	rm -rf catkin_ws/build catkin_ws/devel
