#!/usr/bin/env bash
# `make fly`: the simulator in real time flown by policy_node with the shipped weights
# (launch/fly_policy.launch), over static and dynamic layouts; PILOT=scripted flies the waypoint
# pilot instead (launch/fly.launch). Prints one line per finished episode and a closing summary,
# and exits after EPISODES episodes (EPISODES=0: forever).
# Environment: PILOT (policy | scripted), EPISODES (default 4), LAYOUTS (default "[0,6,1,7]"
# with the policy, "[0]" scripted), SEED (default 1), WEIGHTS (default: the shipped file),
# VIZ=1 (rviz, launch/rviz/uav_nav.rviz), RECORD=1 (a bag under runs/bags/; report it with
# `python -m ppo_trainer.bag_report BAG`).
# Starts its own master on a free port; to join a running master use
#   roslaunch launch/fly.launch episodes:=3
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
PILOT="${PILOT:-policy}"
EPISODES="${EPISODES:-4}"
SEED="${SEED:-1}"
WEIGHTS="${WEIGHTS:-${ROOT}/src/dual_memory_policy/weights/dual_gate.uavw}"
case "${PILOT}" in
  policy) LAYOUTS="${LAYOUTS:-[0,6,1,7]}"; LAUNCH=fly_policy.launch
          if [ ! -s "${WEIGHTS}" ]; then echo "fly: weight file ${WEIGHTS} missing" >&2; exit 1; fi ;;
  scripted) LAYOUTS="${LAYOUTS:-[0]}"; LAUNCH=fly.launch ;;
  *) echo "fly: PILOT must be policy or scripted, got '${PILOT}'" >&2; exit 2 ;;
esac
if [ -z "$(catkin_find --first-only uav_sim uav_sim_node 2>/dev/null)" ]; then
  echo "fly: uav_sim_node not built: run make build" >&2
  exit 1
fi
PORT="$("${PYTHON}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${PORT}"
echo "fly: ${PILOT} pilot, ${EPISODES} episode(s) (0 = forever), layouts ${LAYOUTS}, seed ${SEED}, master ${ROS_MASTER_URI}"
args=(episodes:="${EPISODES}" layouts:="${LAYOUTS}" seed:="${SEED}")
if [ "${PILOT}" = policy ]; then args+=(weights:="${WEIGHTS}"); fi
if [ "${VIZ:-0}" = 1 ]; then args+=(viz:=true); fi
if [ "${RECORD:-0}" = 1 ]; then args+=(record:=true); fi
exec roslaunch -p "${PORT}" --no-summary "${ROOT}/launch/${LAUNCH}" "${args[@]}"
