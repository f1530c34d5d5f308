#!/usr/bin/env bash
# Lockstep ROS-path benchmark (DESIGN 5: >= 1,000 steps/s through real topics). roslaunch starts
# its own master on a free port, so it never meets another master on this machine.
# Usage: bench_lockstep.sh [STEPS]   (default 5000)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${HERE}/../../../scripts/env.sh"
STEPS="${1:-5000}"
PORT="$("${PYTHON}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${PORT}"
LOG="$(mktemp)"
trap 'rm -f "${LOG}"' EXIT
# The client exits after its report; required="true" then shuts the launch down.
timeout 300 roslaunch -p "${PORT}" --no-summary "${HERE}/bench_lockstep.launch" steps:="${STEPS}" \
  > "${LOG}" 2>&1 || true
grep -E '^lockstep through ROS topics' "${LOG}" || { echo "bench_lockstep: no result; roslaunch output:"; tail -30 "${LOG}"; exit 1; }
grep -E '^BENCH ' "${LOG}"
