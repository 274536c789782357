#!/usr/bin/env bash
# The cross build in one command: installs the cross toolchain and qemu when missing, builds
# (or reuses) the armel sysroot, configures the cross-armel preset into build-cross/, builds,
# checks our objects for ARMv5+/VFP instructions, and runs the unit and conformance tests under
# qemu-arm (CPU model pxa250: ARMv5TE without VFP).
#   toolchain/cross-build.sh [extra ctest args]        e.g. toolchain/cross-build.sh -L unit
#   SNAKE3_CROSS_SKIP_TESTS=1 toolchain/cross-build.sh  build and check only
# SNAKE3_WERROR=ON (set by CI) turns warnings into errors, as on the host.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${SNAKE3_JOBS:-$(nproc)}"
t0=$SECONDS
step() { printf '== cross: %s (%ds)\n' "$1" $((SECONDS - t0)); }

step "toolchain and emulator"
toolchain/install-cross-deps.sh
toolchain/check-armv4t.sh --self-test
step "sysroot"
SNAKE3_SYSROOT="$(toolchain/cross-sysroot.sh | tail -n 1)"
export SNAKE3_SYSROOT
step "configure"
cmake --preset cross-armel
step "build"
cmake --build --preset cross-armel -j "$jobs"
step "ARMv4T check of our objects"
toolchain/check-armv4t.sh build-cross
if [ -z "${SNAKE3_CROSS_SKIP_TESTS:-}" ]; then
  step "tests under qemu-arm"
  ctest --preset cross-armel -j "$jobs" "$@"
fi
step "done"
