#!/usr/bin/env bash
# Lockstep ROS-path benchmarks (DESIGN 5: >= 1,000 steps/s through real topics): one vehicle
# answered by an echo client, then four vehicles in one sim process sharing /clock, one client
# each. roslaunch starts its own master on a free port, so it never meets another master.
# Usage: bench_lockstep.sh [STEPS]   (default 5000; the fleet runs STEPS / 2 ticks)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${HERE}/../../../scripts/env.sh"
STEPS="${1:-5000}"
LOG="$(mktemp)"
trap 'rm -f "${LOG}"' EXIT

run() {  # launch file, steps
  local port
  port="$("${PYTHON}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  # The measuring client exits after its report; required="true" then shuts the launch down.
  ROS_MASTER_URI="http://127.0.0.1:${port}" timeout 300 roslaunch -p "${port}" --no-summary \
    "${HERE}/$1" steps:="$2" > "${LOG}" 2>&1 || true
  grep -E '^lockstep through ROS topics' "${LOG}" || { echo "bench_lockstep: no result from $1:"; tail -30 "${LOG}"; return 1; }
  grep -E '^BENCH ' "${LOG}"
}

run bench_lockstep.launch "${STEPS}"
run bench_lockstep_fleet.launch "$((STEPS / 2))"
