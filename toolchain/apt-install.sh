#!/usr/bin/env bash
# Installs the Debian packages given on the command line that are not installed yet, and only
# those: idempotent (a second run installs nothing), sudo when not root, apt waiting up to 10 min
# for a dpkg lock held by another job. Shared by install-deps.sh and install-cross-deps.sh.
#   toolchain/apt-install.sh TAG PACKAGE...      TAG prefixes its messages
set -euo pipefail
tag="${1:?usage: apt-install.sh TAG PACKAGE...}"
shift

missing=()
for p in "$@"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "$tag: all $# packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || {
    echo "$tag: need root or sudo to install: ${missing[*]}" >&2
    exit 1
  }
  sudo="sudo"
fi
echo "$tag: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get -o DPkg::Lock::Timeout=600 update -q
$sudo apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "${missing[@]}"
echo "$tag: done"
