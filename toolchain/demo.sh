#!/usr/bin/env bash
# The main job without hardware: installs what is missing, configures, builds, then runs the
# FUM Snake-3 gait on the in-process virtual servo bus and prints the run summary. When the
# build has the MuJoCo physics backend (libmujoco-dev, installed by install-deps.sh), the
# servos drive a simulated body and the summary ends with how far and how fast its centre of
# mass crawled; without it the simple backend runs the same gait.
#   toolchain/demo.sh [extra snake3 run flags]
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/install-deps.sh
cmake --preset default
cmake --build --preset default -j "$(nproc)"
backend=simple
# The physics backend exists when CMake found MuJoCo's package (sim_bus/physics).
if grep -Eq '^mujoco_DIR:PATH=/' build/CMakeCache.txt; then
  backend=physics
fi
echo "demo: sim.backend=${backend}" >&2
exec build/bin/snake3 run --config configs/fum-snake3.yaml --sim --set "sim.backend=${backend}" \
  --telemetry build/telemetry.csv "$@"
