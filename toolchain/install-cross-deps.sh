#!/usr/bin/env bash
# Installs the Debian 12 packages of the ARM9 cross build, only those that are missing:
# the armel cross compiler (arm-linux-gnueabi-g++ 12, soft-float, ARMv5TE baseline), qemu-user
# (qemu-arm 7.2, to run the cross-built tests and firmware), mmdebstrap (the armel sysroot of
# our dependencies, see cross-sysroot.sh) and socat (pty pairs for ad-hoc serial runs).
# Idempotent: a second run installs nothing. Uses sudo when not root.
#   toolchain/install-cross-deps.sh
set -euo pipefail

packages=(
  crossbuild-essential-armel   # arm-linux-gnueabi-{gcc,g++,binutils} 12.2
  qemu-user                    # qemu-arm (no binfmt_misc here: always run qemu-arm explicitly)
  mmdebstrap                   # builds the armel sysroot from Debian's archive
  socat                        # pty pairs
  file                         # the bundle check reads ELF headers
  time                         # /usr/bin/time: peak resident memory of the emulated run
  ccache                       # the cross build is the slowest job: CI reuses its objects
)

exec "$(dirname "$0")/apt-install.sh" install-cross-deps "${packages[@]}"
