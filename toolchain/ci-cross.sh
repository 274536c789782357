#!/usr/bin/env bash
# CI's cross block, called from .ci/run after the host jobs (it needs the host
# build's build/bin/dxl-sim): the Mini2440 build with Debian's armel toolchain, under qemu-arm.
# Cross toolchain + qemu installed when missing, armel sysroot built or reused (keyed by its
# package list, under ~/.cache/snake3), cross build, ARMv4T instruction check of our objects,
# unit + conformance tests under qemu-arm (pxa250: no VFP), the CPack bundle proved
# self-contained (run from an empty folder, no -L), and the bundle's snake3 under qemu-arm
# driving the host dxl-sim over a pty for a short gait (exit code + telemetry), with the
# per-tick soft-float count of the firmware against the same simulator; then the system calls
# checked against Linux 2.6.32's (check-syscalls.sh) and the system test on a real ARM kernel
# (system-test.sh: two boots; it skips itself with one line when it cannot install qemu); last,
# the board binary's size against its budget (board-size.sh: the ARMv4T build's flags with
# Debian's armel compiler, snake3 only).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
echo "== cross: build, ARMv4T check, tests under qemu-arm"
toolchain/cross-build.sh
echo "== cross: bundle"
toolchain/cross-bundle.sh
echo "== cross: bundle's snake3 under qemu-arm against dxl-sim"
toolchain/cross-sim-run.sh --bundle --softfloat
echo "== cross: system calls against Linux 2.6.32's ARM EABI table (qemu-arm -strace)"
toolchain/check-syscalls.sh
echo "== cross: on a real ARM kernel (qemu-system-arm vexpress-a9, BusyBox init, dxl-sim on a UART)"
toolchain/system-test.sh
echo "== cross: the board binary's size (armel proxy of the ARMv4T build, docs/armv4t.md)"
SNAKE3_BOARD_SIZE_BUDGET="${SNAKE3_BOARD_SIZE_BUDGET:-2460000}" toolchain/board-size.sh
echo "== cross: done in $((SECONDS - t0)) s"
