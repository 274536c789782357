#!/usr/bin/env bash
# The main job without hardware: installs what is missing, configures, builds, then runs the
# FUM Snake-3 gait on the in-process virtual servo bus and prints the run summary.
#   toolchain/demo.sh [extra snake3 run flags]
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/install-deps.sh
cmake --preset default
cmake --build --preset default -j "$(nproc)"
exec build/bin/snake3 run --config configs/fum-snake3.yaml --sim --telemetry build/telemetry.csv "$@"
