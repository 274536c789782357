#!/usr/bin/env bash
# Installs the Debian 12 packages snake3 needs on the host, only those that are missing.
# Idempotent: a second run installs nothing. Uses sudo when not root. Prints what it does.
#   toolchain/install-deps.sh            host build, tests, benchmarks, fuzzing
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libserial-dev      # hal/: the TTY backend (LibSerial::SerialPort)
  libeigen3-dev      # gait/: dynamics
  libspdlog-dev libfmt-dev   # logging (firmware only)
  libyaml-cpp-dev    # configuration files and dxl-sim chain descriptions
  libcli11-dev       # command lines of snake3, dxl-sim and the tools (header only)
  libgtest-dev libgmock-dev libbenchmark-dev
  libcairo2-dev      # snake3 plan --plot: PNG plots with anti-aliased text
  libmujoco-dev libqhull-dev   # optional: sim.backend physics; MuJoCo's CMake package needs qhull
  libnlopt-cxx-dev   # optional: snake3 tune's optimiser (LN_COBYLA on its model), with MuJoCo
  clang-14 libfuzzer-14-dev libclang-rt-14-dev   # the status-parser fuzzer
  clang-format clang-tidy
  libcpp-httplib-dev nlohmann-json3-dev   # snake3 run --http: the operator console
  chromium python3   # the console's browser test (headless, over the DevTools protocol)
  time bc            # toolchain/run-memory.sh: a run's peak memory (GNU time -v)
)

exec "$(dirname "$0")/apt-install.sh" install-deps "${packages[@]}"
