#!/usr/bin/env bash
# The whole test suite on the host: installs what is missing, configures, builds, runs ctest.
#   toolchain/test.sh [extra ctest args]      e.g. toolchain/test.sh -L conformance
# SNAKE3_WERROR=ON (set by CI) turns warnings into errors.
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/install-deps.sh
cmake --preset default
cmake --build --preset default -j "$(nproc)"
ctest --preset default -j "$(nproc)" "$@"
