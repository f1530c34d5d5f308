#!/usr/bin/env bash
# Fault test of a `make train` run (issue 8, 7): scripts/train.sh on one RUN_DIR, whose trainer is
# SIGKILLed at KILLS random moments; after each kill train.sh (which then stops its workers) is
# started again on the same RUN_DIR, and the trainer must resume from the checkpoint the kill
# left ("resumed at update C" in trainer.log, C read from checkpoint.pt after the kill). The last
# start runs to STEPS. Then `python -m ppo_trainer.run_check` checks that updates.csv has no hole
# (updates 1..N once each in order, versions = updates, training_step the running sum of
# batch_steps; its docstring has the full rule) and that the final weight file verifies and
# holds the checkpoint's model, and a fixed-weights rollout_worker (the C++ loader, reference
# replay included) flies it. Prints "chaos_train: PASS ..." or "chaos_train: FAIL ..."; exit 0 / 1.
#
# Environment (all optional):
#   KILLS 5   STEPS 100000  VARIANT mlp   WORKERS 2   ENVS 4   LAYOUTS 0-5
#   KILL_WINDOW_S 15   each kill lands uniformly in [0, KILL_WINDOW_S) s after that start's
#                      trainer printed its start line (so kills hit collection, updates, exports
#                      and checkpoint writes alike)
#   CHAOS_SEED         seed of the kill moments (default: random, printed)
#   RUN_DIR            (runs/chaos_<timestamp>; must not hold a run yet)
#   TRAINER_CONFIG, PREFIX, UAVNAV_LCM_URL, ROLLOUT_WORKER: passed to scripts/train.sh
set -uo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"

KILLS="${KILLS:-5}"
export STEPS="${STEPS:-100000}" VARIANT="${VARIANT:-mlp}" WORKERS="${WORKERS:-2}" ENVS="${ENVS:-4}"
export LAYOUTS="${LAYOUTS:-0-5}" PREFIX="${PREFIX:-UAVNAV_CHAOS_$$_}"
KILL_WINDOW_S="${KILL_WINDOW_S:-15}"
CHAOS_SEED="${CHAOS_SEED:-$((RANDOM * 32768 + RANDOM))}"
RUN_DIR="${RUN_DIR:-runs/chaos_$(date +%Y%m%d_%H%M%S)}"
WORKER_BIN="${ROLLOUT_WORKER:-${ROOT}/catkin_ws/devel/lib/rollout_worker/rollout_worker}"
START_TIMEOUT_S=300

if [ -e "${RUN_DIR}/checkpoint.pt" ]; then
  echo "chaos_train: FAIL: ${RUN_DIR} already holds a run" >&2
  exit 1
fi
mkdir -p "${RUN_DIR}"
export RUN_DIR="$(cd "${RUN_DIR}" && pwd)"
LOG="${RUN_DIR}/trainer.log"
RANDOM="${CHAOS_SEED}"
echo "chaos_train: ${VARIANT}, ${STEPS} steps, ${WORKERS} x ${ENVS} envs, ${KILLS} SIGKILLs of the trainer" \
  "within ${KILL_WINDOW_S} s of each start, seed ${CHAOS_SEED}; run directory ${RUN_DIR}"

fail() {
  echo "chaos_train: FAIL: $*"
  exit 1
}

train_pid=""
stop_train() {
  [ -n "${train_pid}" ] && kill -TERM "${train_pid}" 2>/dev/null && wait "${train_pid}" 2>/dev/null
  exit 130
}
trap stop_train INT TERM

# The trainer's start lines (a killed trainer's progress bar leaves its line open, so the next
# start line may follow it on the same line).
start_lines() { grep -ao '\[ppo_trainer\] variant.*' "${LOG}" 2>/dev/null; }
starts() { start_lines | wc -l; }

checkpoint_update() {
  "${PYTHON}" -c 'import sys; from ppo_trainer import checkpoint as c
s = c.load(sys.argv[1], restore_rng=False); print("none" if s is None else s["update"])' "${RUN_DIR}/checkpoint.pt"
}

# Starts train.sh in the background (its own process group: train.sh's Ctrl-C handling needs
# job control) and waits for its trainer's start line; sets train_pid.
start_train() {
  local before="$1" deadline=$((SECONDS + START_TIMEOUT_S))
  set -m
  bash scripts/train.sh >> "${RUN_DIR}/train_sh.log" 2>&1 &
  train_pid=$!
  set +m
  while [ "$(starts)" -le "${before}" ]; do
    kill -0 "${train_pid}" 2>/dev/null || fail "train.sh exited before its trainer started (${RUN_DIR}/train_sh.log)"
    [ "${SECONDS}" -lt "${deadline}" ] || fail "no trainer start line in ${START_TIMEOUT_S} s"
    sleep 0.2
  done
}

expected="fresh start"
for ((k = 1; k <= KILLS + 1; k++)); do
  start_train "$((k - 1))"
  start_lines | tail -n 1 | grep -q "${expected}" ||
    fail "start ${k}: expected '${expected}', trainer said: $(start_lines | tail -n 1)"
  if [ "${k}" -gt "${KILLS}" ]; then
    wait "${train_pid}"
    status=$?
    train_pid=""
    [ "${status}" -eq 0 ] || fail "the last start (${expected}) exited ${status}"
    echo "chaos_train: start ${k} (${expected}) ran to the end"
    break
  fi
  delay_ds=$((RANDOM % (KILL_WINDOW_S * 10)))
  sleep "$((delay_ds / 10)).$((delay_ds % 10))"
  trainer="$(pgrep -P "${train_pid}" -f 'ppo_trainer\.trainer' || true)"
  [ -n "${trainer}" ] || fail "start ${k}: the run ended before kill ${k} (raise STEPS)"
  rows=$(($(wc -l < "${RUN_DIR}/logs/updates.csv" 2>/dev/null || echo 1) - 1))
  kill -KILL "${trainer}"
  wait "${train_pid}"
  train_pid=""
  at="$(checkpoint_update)"
  echo "chaos_train: kill ${k} at +${delay_ds}00 ms after start ${k} (${expected}): ${rows} rows in updates.csv, checkpoint at update ${at}"
  if [ "${at}" = "none" ]; then expected="fresh start"; else expected="resumed at update ${at}"; fi
done

echo "chaos_train: checking ${RUN_DIR}"
"${PYTHON}" -m ppo_trainer.run_check "${RUN_DIR}" --min-steps "${STEPS}" || fail "run_check"
"${WORKER_BIN}" --weights "${RUN_DIR}/weights/policy_latest.uavw" --deterministic --num_envs=1 --max_steps=64 \
  --print_stats > "${RUN_DIR}/final_weights_check.log" 2>&1 ||
  fail "the C++ loader refused the final weights: $(tail -n 3 "${RUN_DIR}/final_weights_check.log")"
echo "chaos_train: PASS: ${KILLS} SIGKILLs, every start resumed from the checkpoint the kill left, updates.csv" \
  "without a hole, final weights verified by ppo_trainer.weights and the C++ loader"
