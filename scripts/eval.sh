#!/usr/bin/env bash
# `make eval` (docs/evaluation.md): ppo_trainer.evaluate flies WEIGHTS deterministically through
# the C++ rollout worker on fixed episodes of each layout set and prints the summary.
#
# Environment: WEIGHTS (required), SET (all), EPISODES (50), SEED (1), OUT (runs/eval/<name>_seed<SEED>)
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
args=(--weights "${WEIGHTS:?WEIGHTS=FILE is required}" --set "${SET:-all}" --episodes "${EPISODES:-50}"
      --seed "${SEED:-1}")
if [ -n "${OUT:-}" ]; then args+=(--out "${OUT}"); fi
exec "${PYTHON}" -m ppo_trainer.evaluate "${args[@]}"
