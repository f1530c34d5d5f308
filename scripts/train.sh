#!/usr/bin/env bash
# `make train` (fast path): ppo_trainer (one thread, two during updates) fed over LCM by WORKERS
# rollout_worker processes of ENVS simulated corridors each. Stops at STEPS training steps;
# Ctrl-C (SIGINT) or SIGTERM to this script stops everything cleanly: the trainer finishes the
# update in progress, writes its checkpoint and logs and exits 0; workers end their episodes. Rollout and update alternate (on-policy), so the workers and the trainer take
# turns on the two cores.
#
# Environment (all optional):
#   VARIANT  mlp | lstm | transformer | dual (default dual)     STEPS  training steps (3000000)
#   WORKERS  worker processes (2)   ENVS  environments per worker (8)   LAYOUTS  e.g. 0-5 (0-5)
#   SEED     first seed (1)         RUN_DIR  output directory (runs/<timestamp>_<variant>; an
#            existing one with a checkpoint is resumed, and its logs are appended to)
#   TRAINER_CONFIG  trainer YAML (src/ppo_trainer/config/trainer.yaml)
#   WORKER_CONFIG   worker YAML (src/rollout_worker/config/rollout_worker.yaml)
#   WORKER_ARGS     extra worker flags, e.g. "--sim.world.obstacle_density_per_m2=0"
#   INIT_WEIGHTS    a weight file a fresh run starts from (fine-tuning; ignored on resume)
#   PREFIX   LCM channel prefix (UAVNAV_<pid>_: a run of its own on a shared network)
#   UAVNAV_LCM_URL  LCM URL of the trainer and the workers (scripts/env.sh's default)
#   ROLLOUT_WORKER  the worker binary (catkin_ws/devel/lib/rollout_worker/rollout_worker)
set -euo pipefail
# A shell started in the background of another script begins with SIGINT ignored, and bash cannot
# trap a signal ignored on entry: start again with SIGINT at its default, so Ctrl-C and kill -INT
# stop the run however it was launched.
if [ -n "$(trap -p INT)" ] && [ -z "${UAVNAV_TRAIN_SIGINT_RESET:-}" ]; then
  UAVNAV_TRAIN_SIGINT_RESET=1 exec env --default-signal=INT bash "$0" "$@"
fi
source "$(dirname "$0")/env.sh"
cd "${ROOT}"

VARIANT="${VARIANT:-dual}"
STEPS="${STEPS:-3000000}"
WORKERS="${WORKERS:-2}"
ENVS="${ENVS:-8}"
LAYOUTS="${LAYOUTS:-0-5}"
SEED="${SEED:-1}"
RUN_DIR="${RUN_DIR:-runs/$(date +%Y%m%d_%H%M%S)_${VARIANT}}"
TRAINER_CONFIG="${TRAINER_CONFIG:-src/ppo_trainer/config/trainer.yaml}"
WORKER_CONFIG="${WORKER_CONFIG:-src/rollout_worker/config/rollout_worker.yaml}"
WORKER_ARGS="${WORKER_ARGS:-}"
PREFIX="${PREFIX:-UAVNAV_$$_}"
KEY="${ROOT}/config/lcm_hmac.key"
WORKER_BIN="${ROLLOUT_WORKER:-${ROOT}/catkin_ws/devel/lib/rollout_worker/rollout_worker}"

case "${VARIANT}" in
  mlp | lstm | transformer | dual) ;;
  *) echo "train: VARIANT must be mlp, lstm, transformer or dual, not '${VARIANT}'" >&2; exit 2 ;;
esac
if [ ! -x "${WORKER_BIN}" ]; then
  echo "train: ${WORKER_BIN} missing: run make build" >&2
  exit 1
fi
if [ ! -s "${KEY}" ]; then
  echo "train: ${KEY} missing: run make setup" >&2
  exit 1
fi
mkdir -p "${RUN_DIR}"
RUN_DIR="$(cd "${RUN_DIR}" && pwd)"

echo "train: ${VARIANT}, ${STEPS} steps, ${WORKERS} worker(s) x ${ENVS} envs on layouts ${LAYOUTS}, seed ${SEED}"
echo "train: run directory ${RUN_DIR}"
echo "train:   weights     ${RUN_DIR}/weights/ (policy_latest.uavw = newest)"
echo "train:   checkpoint  ${RUN_DIR}/checkpoint.pt"
echo "train:   logs        ${RUN_DIR}/logs/ (updates.csv, episodes.csv), trainer.log, worker_<i>.log"
echo "train:   curves      ${PYTHON} scripts/plot_training.py ${RUN_DIR}/logs"

# Job control: background jobs of a script otherwise start with SIGINT ignored (Python would
# then never raise KeyboardInterrupt); each gets its own process group and the trap below
# forwards Ctrl-C to every one of them.
set -m
pids=()
stop_all() {
  trap - INT TERM
  echo "train: stopping"
  for p in "${pids[@]}"; do kill -INT "${p}" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "${p}" 2>/dev/null || true; done
  exit 130
}
trap stop_all INT TERM

"${PYTHON}" -m ppo_trainer.trainer --config "${TRAINER_CONFIG}" --out "${RUN_DIR}" --variant "${VARIANT}" \
  --steps "${STEPS}" --seed "${SEED}" --lcm-url "${UAVNAV_LCM_URL}" --prefix "${PREFIX}" --key-file "${KEY}" \
  ${INIT_WEIGHTS:+--init-weights "${INIT_WEIGHTS}"} \
  > >(tee -a "${RUN_DIR}/trainer.log") 2>&1 &
trainer=$!
pids+=("${trainer}")

for ((i = 1; i <= WORKERS; i++)); do
  # shellcheck disable=SC2086
  "${WORKER_BIN}" --config "${WORKER_CONFIG}" --producer_id "${i}" --num_envs "${ENVS}" \
    --layouts "${LAYOUTS}" --seed "${SEED}" --channel_prefix "${PREFIX}" --key_file "${KEY}" \
    --lcm_url "${UAVNAV_LCM_URL}" ${WORKER_ARGS} >> "${RUN_DIR}/worker_${i}.log" 2>&1 &
  pids+=("$!")
done

status=0
wait "${trainer}" || status=$?
for p in "${pids[@]:1}"; do kill -INT "${p}" 2>/dev/null || true; done
for p in "${pids[@]:1}"; do wait "${p}" 2>/dev/null || true; done
tail -n 1 "${RUN_DIR}"/worker_*.log
echo "train: done (trainer exit ${status}); run directory ${RUN_DIR}"
exit "${status}"
