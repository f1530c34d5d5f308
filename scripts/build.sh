#!/usr/bin/env bash
# Builds the catkin workspace (Release) with the venv's Python.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
catkin_make -C catkin_ws --source src -DPYTHON_EXECUTABLE="${PYTHON}" -DCMAKE_BUILD_TYPE=Release \
  -j"$(nproc)" "$@"
