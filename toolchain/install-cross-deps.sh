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

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-cross-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || {
    echo "install-cross-deps: need root or sudo to install: ${missing[*]}" >&2
    exit 1
  }
  sudo="sudo"
fi
echo "install-cross-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get -o DPkg::Lock::Timeout=600 update -q
$sudo apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "${missing[@]}"
echo "install-cross-deps: done"
