# Sourced by the ARMv4T scripts: where the toolchain, its build and its sysroot live.
# Override SNAKE3_ARMV4T_DIR to keep several caches apart (default ~/.cache/snake3/armv4t).
SNAKE3_ARMV4T_DIR="${SNAKE3_ARMV4T_DIR:-${HOME}/.cache/snake3/armv4t}"
SNAKE3_ARMV4T_TARGET="arm-linux-uclibcgnueabi"
SNAKE3_ARMV4T_PREFIX="${SNAKE3_ARMV4T_DIR}/toolchain"
# The C library, the kernel headers and (after build-deps.sh) our dependencies.
SNAKE3_ARMV4T_SYSROOT="${SNAKE3_ARMV4T_PREFIX}/${SNAKE3_ARMV4T_TARGET}/sysroot"
# A complete toolchain is one whose last stage (verify) left its stamp.
SNAKE3_ARMV4T_STAMP="${SNAKE3_ARMV4T_DIR}/build/stamps/verify.done"
export SNAKE3_ARMV4T_DIR SNAKE3_ARMV4T_TARGET SNAKE3_ARMV4T_PREFIX SNAKE3_ARMV4T_SYSROOT \
  SNAKE3_ARMV4T_STAMP
