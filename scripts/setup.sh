#!/usr/bin/env bash
# One-time, idempotent machine set-up for a fresh Debian 12: Debian's ROS 1, ODE, Eigen, LCM,
# torch with OpenBLAS, and a venv (system site packages) holding PyPI's lcm module.
# Run as root (or with sudo available). Safe to run twice: it installs only what is missing.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${ROOT}/.venv"
LCM_PY_VERSION="1.5.3"

APT_PACKAGES=(
  build-essential cmake
  ros-core-dev catkin python3-catkin-pkg python3-rospy python3-rostest librostest-dev
  python3-roslaunch rosbash libroscpp-dev libtf2-ros-dev python3-tf2-ros
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libstd-srvs-dev
  libdiagnostic-msgs-dev python3-diagnostic-msgs
  python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-std-srvs
  python3-rosbag python3-rostopic python3-rosnode python3-rosservice
  libgtest-dev liblcm-dev liblcm-bin libode-dev libeigen3-dev libssl-dev nlohmann-json3-dev libxtensor-dev libyaml-dev
  python3-torch python3-numpy python3-scipy python3-matplotlib python3-tqdm python3-pytest
  python3-venv libopenblas0-pthread iproute2
  libvisualization-msgs-dev python3-visualization-msgs rviz xvfb python3-pil
  python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev
)

step() { echo "[setup] $*"; }
fail() { echo "[setup] FAILED: $*" >&2; exit 1; }

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || fail "not root and no sudo: run as root"
  SUDO="sudo"
fi

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  step "apt-get update"
  $SUDO apt-get update -qq || fail "apt-get update"
  step "installing ${#missing[@]} Debian packages: ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    || fail "apt-get install ${missing[*]}"
else
  step "Debian packages: all present"
fi

if [ ! -x "${VENV}/bin/python" ]; then
  step "creating venv ${VENV} (system site packages)"
  /usr/bin/python3 -m venv --system-site-packages "${VENV}" || fail "venv creation"
fi
if ! "${VENV}/bin/python" -c "import lcm, sys; sys.exit(0)" 2>/dev/null \
   || [ "$("${VENV}/bin/pip" show lcm 2>/dev/null | awk '/^Version/{print $2}')" != "${LCM_PY_VERSION}" ]; then
  step "pip install lcm==${LCM_PY_VERSION} into the venv"
  "${VENV}/bin/pip" install -q "lcm==${LCM_PY_VERSION}" || fail "pip install lcm==${LCM_PY_VERSION}"
fi
"${VENV}/bin/python" -c "import rospy, torch, numpy, lcm" || fail "venv cannot import rospy/torch/numpy/lcm"

KEY="${ROOT}/config/lcm_hmac.key"
if [ ! -s "${KEY}" ]; then
  step "creating local LCM HMAC key ${KEY}"
  mkdir -p "$(dirname "${KEY}")"
  head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "${KEY}"
  chmod 600 "${KEY}"
fi
step "done"
