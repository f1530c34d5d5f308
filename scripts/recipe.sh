#!/usr/bin/env bash
# `make recipe`: the dual policy's whole training in one command, within 3M environment steps
# (docs/training.md, "The recipe"): PPO on the static layouts (0-5 and 100 generated ones) for
# PPO_STEPS, then DAgger from the privileged oracle (src/ppo_trainer/config/dagger_recipe.yaml)
# until the budget of environment steps is spent. A second call resumes where the first stopped.
#
# Environment (all optional):
#   VARIANT    model: dual, mlp, lstm, transformer (dual; the others are Table 2's rows)
#   SEED       PPO and DAgger seed (2)          RUN_DIR  output directory (runs/recipe_s<SEED>)
#   PPO_STEPS  steps of the PPO phase (1200000) STEPS    budget in all, PPO steps included (3000000)
# The result is RUN_DIR/dagger/policy_final.uavw; fly it with
#   make eval WEIGHTS=RUN_DIR/dagger/policy_final.uavw SET=all EPISODES=96 SEED=<one you did not tune on>
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"

VARIANT="${VARIANT:-dual}"
SEED="${SEED:-2}"
RUN_DIR="${RUN_DIR:-runs/recipe_s${SEED}}"
PPO_STEPS="${PPO_STEPS:-1200000}"
STEPS="${STEPS:-3000000}"
if [ "${PPO_STEPS}" -ge "${STEPS}" ]; then
  echo "recipe: PPO_STEPS (${PPO_STEPS}) leaves nothing of STEPS (${STEPS}) for DAgger" >&2
  exit 2
fi

echo "recipe: phase 1, PPO of the ${VARIANT} model for ${PPO_STEPS} steps into ${RUN_DIR}/ppo"
VARIANT="${VARIANT}" SEED="${SEED}" STEPS="${PPO_STEPS}" RUN_DIR="${RUN_DIR}/ppo" \
  LAYOUTS="0-5,$(seq -s, 200 2 398)" TRAINER_CONFIG=src/ppo_trainer/config/trainer_generated.yaml \
  bash scripts/train.sh

echo "recipe: phase 2, DAgger from ${RUN_DIR}/ppo/weights/policy_latest.uavw until ${STEPS} steps in all"
"${PYTHON}" -m ppo_trainer.dagger --run "${RUN_DIR}/dagger" --config src/ppo_trainer/config/dagger_recipe.yaml \
  --init "${RUN_DIR}/ppo/weights/policy_latest.uavw" --seed "${SEED}" --step-budget "${STEPS}"
echo "recipe: done: ${RUN_DIR}/dagger/policy_final.uavw (curve ${RUN_DIR}/dagger/dagger.png)"
