#!/usr/bin/env bash
# `make fly`: the simulator in real time with the scripted waypoint pilot (launch/fly.launch).
# Prints one line per finished episode and exits after EPISODES episodes (EPISODES=0: forever).
# Environment: EPISODES (default 3), LAYOUTS (default "[0]", e.g. "[0,1,2,6]"), SEED (default 1).
# Starts its own master on a free port; to join a running master use
#   roslaunch launch/fly.launch episodes:=3
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
EPISODES="${EPISODES:-3}"
LAYOUTS="${LAYOUTS:-[0]}"
SEED="${SEED:-1}"
if [ -z "$(catkin_find --first-only uav_sim uav_sim_node 2>/dev/null)" ]; then
  echo "fly: uav_sim_node not built: run make build" >&2
  exit 1
fi
PORT="$("${PYTHON}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${PORT}"
echo "fly: ${EPISODES} episode(s) (0 = forever), layouts ${LAYOUTS}, seed ${SEED}, master ${ROS_MASTER_URI}"
exec roslaunch -p "${PORT}" --no-summary "${ROOT}/launch/fly.launch" \
  episodes:="${EPISODES}" layouts:="${LAYOUTS}" seed:="${SEED}"
