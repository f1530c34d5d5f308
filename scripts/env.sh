# Sourced by the Makefile's scripts: the project's Python (venv over Debian's system Python, never
# the pyenv shim) first on PATH, then the catkin devel space if built.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="${ROOT}/.venv/bin:/usr/bin:/bin:${PATH}"
export PYTHON="${ROOT}/.venv/bin/python"
export ROS_HOME="${ROS_HOME:-${ROOT}/catkin_ws/ros_home}"
if [ -f "${ROOT}/catkin_ws/devel/setup.bash" ]; then
  # shellcheck disable=SC1091
  set +u; source "${ROOT}/catkin_ws/devel/setup.bash"; set -u
fi
export PYTHONPATH="${ROOT}/src/ppo_trainer/src:${PYTHONPATH:-}"
# LCM stays host-local by default (ttl=0); the receive buffer keeps bursts of chunks.
export UAVNAV_LCM_URL="${UAVNAV_LCM_URL:-udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608}"
# torch.set_num_threads(1) does not reach OpenBLAS's own pool; one thread is fastest at this
# model size and leaves the second core to the simulator (ENVIRONMENT.md).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
