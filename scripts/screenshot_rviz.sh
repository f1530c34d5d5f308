#!/usr/bin/env bash
# Renders a running flight in rviz to a PNG without a screen: a virtual X display (Debian's
# xvfb), its own ROS master, launch/fly_policy.launch viz:=true (the shipped weights; PILOT=scripted:
# launch/fly.launch), WAIT seconds of flight, then a grab of the display (python3-pil's ImageGrab)
# and everything stopped again. rviz draws with Mesa's software renderer.
#   bash scripts/screenshot_rviz.sh [OUT.png]        (default docs/images/rviz_flight.png)
# Environment: PILOT (policy | scripted), LAYOUTS (default "[9]": rotated boxes, cylinders and
# movers), SEED (default 1), WAIT (seconds of flight before the grab, default 16), SIZE (1280x800).
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
OUT="${1:-${ROOT}/docs/images/rviz_flight.png}"
PILOT="${PILOT:-policy}"
LAYOUTS="${LAYOUTS:-[9]}"
SEED="${SEED:-1}"
WAIT="${WAIT:-16}"
SIZE="${SIZE:-1280x800}"
for tool in Xvfb rviz roslaunch; do
  command -v "${tool}" >/dev/null || { echo "screenshot_rviz: ${tool} missing (scripts/setup.sh installs xvfb and rviz)" >&2; exit 1; }
done
case "${PILOT}" in
  policy) LAUNCH=fly_policy.launch ;;
  scripted) LAUNCH=fly.launch ;;
  *) echo "screenshot_rviz: PILOT must be policy or scripted, got '${PILOT}'" >&2; exit 2 ;;
esac

# A free display number (no lock file) and a free port for the master.
display=90
while [ -e "/tmp/.X${display}-lock" ] || [ -e "/tmp/.X11-unix/X${display}" ]; do display=$((display + 1)); done
PORT="$("${PYTHON}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${PORT}" DISPLAY=":${display}"
LOG_DIR="$(mktemp -d)"
xvfb_pid="" launch_pid=""
cleanup() {
  if [ -n "${launch_pid}" ]; then kill -INT "${launch_pid}" 2>/dev/null || true; wait "${launch_pid}" 2>/dev/null || true; fi
  if [ -n "${xvfb_pid}" ]; then kill "${xvfb_pid}" 2>/dev/null || true; wait "${xvfb_pid}" 2>/dev/null || true; fi
}
trap cleanup EXIT

Xvfb "${DISPLAY}" -screen 0 "${SIZE}x24" -nolisten tcp > "${LOG_DIR}/xvfb.log" 2>&1 &
xvfb_pid=$!
sleep 1
kill -0 "${xvfb_pid}" 2>/dev/null || { echo "screenshot_rviz: Xvfb did not start:" >&2; cat "${LOG_DIR}/xvfb.log" >&2; exit 1; }

echo "screenshot_rviz: ${LAUNCH} layouts ${LAYOUTS} seed ${SEED} on display ${DISPLAY}, grab after ${WAIT} s"
roslaunch -p "${PORT}" --no-summary "${ROOT}/launch/${LAUNCH}" viz:=true episodes:=0 \
  layouts:="${LAYOUTS}" seed:="${SEED}" > "${LOG_DIR}/launch.log" 2>&1 &
launch_pid=$!
sleep "${WAIT}"
kill -0 "${launch_pid}" 2>/dev/null || { echo "screenshot_rviz: the launch ended early:" >&2; tail -20 "${LOG_DIR}/launch.log" >&2; exit 1; }

mkdir -p "$(dirname "${OUT}")"
"${PYTHON}" - "${DISPLAY}" "${OUT}" <<'EOF'
import sys
from PIL import ImageGrab

image = ImageGrab.grab(xdisplay=sys.argv[1])
colors = image.getcolors(256)  # None: more than 256 colours, a drawn scene
if colors is not None and len(colors) < 16:
    sys.exit(f"screenshot_rviz: the display looks blank ({image.size[0]}x{image.size[1]})")
image.save(sys.argv[2])
print(f"screenshot_rviz: wrote {sys.argv[2]} ({image.size[0]}x{image.size[1]})")
EOF
grep -E '^episode ' "${LOG_DIR}/launch.log" | tail -3 || true
rm -rf "${LOG_DIR}"
