#!/usr/bin/env bash
# Runs every benchmark of the stack and prints their numbers; each figure also as a line
#   BENCH {"name": "<component>.<figure>", "value": <number>, "unit": "<unit>"}
# Ratios (C++ vs torch) are computed from figures measured in this same run.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
DEVEL="${ROOT}/catkin_ws/devel"
LOG="$(mktemp)"
trap 'rm -f "${LOG}"' EXIT

run() {  # run a benchmark pinned to one core, keep its output
  echo "== $*"
  taskset -c 0 "$@" 2>&1 | tee -a "${LOG}"
}

cpu="$(lscpu | sed -nE 's/^Model name: +//p' | head -1)"
l2="$(lscpu | sed -nE 's/^L2 cache: +//p' | head -1)"
"${PYTHON}" -c 'import json,sys; print("BENCH " + json.dumps({"name": "machine", "value": 0, "unit": "", "cpu": sys.argv[1], "l2": sys.argv[2], "cores": int(sys.argv[3])}))' \
  "${cpu}" "${l2}" "$(nproc)"

run "${DEVEL}/lib/uav_sim/bench_sim_headless"
echo "== lockstep through ROS topics"
bash "${ROOT}/src/uav_sim/bench/bench_lockstep.sh" 2>&1 | tee -a "${LOG}"
# Not pinned: the simulator and the eight policy nodes share both cores.
echo "== fleet: 8 vehicles and 8 policy nodes in real time for 60 s (launch/fleet.launch)"
"${PYTHON}" "${ROOT}/scripts/bench_fleet.py" --vehicles 8 --seconds 60 2>&1 | tee -a "${LOG}"
run "${DEVEL}/lib/dual_memory_policy/bench_policy"
run "${PYTHON}" "${ROOT}/src/ppo_trainer/bench/bench_policy_torch.py"

# speedup of the C++ step over the torch step of the same model, same run
"${PYTHON}" - "${LOG}" <<'PY'
import json, re, sys
figures = {}
for line in open(sys.argv[1]):
    m = re.match(r"^BENCH (\{.*\})\s*$", line.strip())
    if m:
        d = json.loads(m.group(1))
        figures[d["name"]] = d["value"]
for name, torch_us in sorted(figures.items()):
    m = re.match(r"^policy\.(\w+)\.torch_step_median$", name)
    cpp_us = figures.get(f"policy.{m.group(1)}.step_median") if m else None
    if cpp_us:
        ratio = torch_us / cpp_us
        print(f"policy.{m.group(1)}: C++ {cpp_us:.1f} us vs torch {torch_us:.1f} us -> {ratio:.1f}x")
        print("BENCH " + json.dumps({"name": f"policy.{m.group(1)}.speedup_vs_torch",
                                     "value": round(ratio, 2), "unit": "ratio"}))
PY

# ---- trainer: the PPO update on 1 and 2 threads, its phases, export, LCM intake (both cores) -------
BENCH_TRAINER="${ROOT}/src/ppo_trainer/bench/bench_trainer.py"
echo "== ${PYTHON} ${BENCH_TRAINER}"
"${PYTHON}" "${BENCH_TRAINER}" 2>&1 | tee -a "${LOG}"

# ---- fast path (rollout_worker): rollout throughput, a real short run, the 3M-step projection ----
echo "== rollout workers (dual, 16 envs, fixed weights): one, then two at once"
bash "${ROOT}/src/rollout_worker/bench/bench_rollout.sh" "${DEVEL}" "${ROOT}/catkin_ws/build" 2>&1 | tee -a "${LOG}"
if ! grep -q '"trainer.update.cycle_s"' "${LOG}"; then
  "${PYTHON}" "${BENCH_TRAINER}" --skip-intake 2>&1 | tee -a "${LOG}"
fi
REAL_UPDATES=20
echo "== real run: make train's recipe (dual, 2 workers x 8 envs, layouts 0-5) for ${REAL_UPDATES} updates"
REAL_DIR="$(mktemp -d)"
trap 'rm -f "${LOG}"; rm -rf "${REAL_DIR}"' EXIT
if ! RUN_DIR="${REAL_DIR}" VARIANT=dual STEPS=$((REAL_UPDATES * 2048)) WORKERS=2 ENVS=8 LAYOUTS=0-5 \
    PREFIX="BENCHTRAIN$$_" bash "${ROOT}/scripts/train.sh" > "${REAL_DIR}/train.out" 2>&1; then
  tail -n 20 "${REAL_DIR}/train.out" "${REAL_DIR}/trainer.log" >&2
  exit 1
fi
"${PYTHON}" "${BENCH_TRAINER}" --real-run "${REAL_DIR}" 2>&1 | tee -a "${LOG}"
"${PYTHON}" "${ROOT}/src/rollout_worker/bench/project_recipe.py" "${LOG}"
# The shipped run's own logs: wall clock to 90 % training success on the static layouts (its PPO
# phase ends below that, so the DAgger student's own flights on the training layouts count).
"${PYTHON}" "${ROOT}/src/ppo_trainer/bench/time_to_success.py" "${ROOT}/results/recipe1200k_s2/ppo/episodes.csv" \
  --dagger "${ROOT}/results/recipe1200k_s2/dagger/dagger.csv"
