#!/usr/bin/env bash
# Fetches and unpacks a Debian 12 source package (Debian's patches applied) into DIR and prints
# the unpacked source folder on the last line of stdout:
#   toolchain/armv4t/deb-source.sh SOURCE-PACKAGE DIR
#
# apt only serves source packages through a `deb-src` entry, which a stock Debian 12 image does
# not have. When apt cannot find SOURCE-PACKAGE, this script adds one entry for every bookworm
# suite the machine already uses for binary packages, at the same mirror (deb822 format, as
# Debian 12 writes /etc/apt/sources.list.d/debian.sources), in
# /etc/apt/sources.list.d/snake3-deb-src.sources, and runs `apt-get update` once. The file is
# only written when it is missing and no deb-src entry for bookworm exists, so a second run
# changes nothing. sudo when not root, as in
# toolchain/apt-install.sh; dpkg-dev (dpkg-source, which unpacks) is installed when missing.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
pkg="${1:?usage: deb-source.sh SOURCE-PACKAGE DIR}"
dir="${2:?usage: deb-source.sh SOURCE-PACKAGE DIR}"
list=/etc/apt/sources.list.d/snake3-deb-src.sources

served() {
  apt-cache showsrc --only-source "${pkg}" 2>/dev/null | grep -q '^Package:'
}

"${here}/../apt-install.sh" deb-source dpkg-dev >&2

if ! served; then
  sudo=""
  if [[ "$(id -u)" -ne 0 ]]; then
    command -v sudo >/dev/null || {
      echo "deb-source: need root or sudo to add ${list}" >&2
      exit 1
    }
    sudo="sudo"
  fi
  # A deb-src entry of the machine's own (Sources targets of bookworm) only needs the update.
  # shellcheck disable=SC2016 # $(RELEASE) and the like are apt's format fields, not bash's.
  if [[ ! -f "${list}" ]] && ! apt-get indextargets --format '$(RELEASE)' 'Created-By: Sources' |
    grep -q '^bookworm'; then
    # The binary indexes apt already has: "<mirror> <suite>" for each bookworm suite's main.
    # shellcheck disable=SC2016
    mapfile -t repos < <(apt-get indextargets --format '$(REPO_URI) $(RELEASE)' \
      'Created-By: Packages' 'Target-Of: deb' 'Component: main' | grep ' bookworm' | sort -u)
    if [[ ${#repos[@]} -eq 0 ]]; then
      echo "deb-source: apt has no Debian 12 (bookworm) main entry to take the mirror from" >&2
      exit 1
    fi
    signed=""
    if [[ -f /usr/share/keyrings/debian-archive-keyring.gpg ]]; then
      signed="Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg"
    fi
    entries="$(printf '%s\n' "${repos[@]}" | awk -v signed="${signed}" '
      { if ($1 in suites) suites[$1] = suites[$1] " " $2; else suites[$1] = $2 }
      END {
        for (uri in suites) {
          print "Types: deb-src"; print "URIs: " uri; print "Suites: " suites[uri]
          print "Components: main"; if (signed != "") print signed; print ""
        }
      }')"
    echo "deb-source: adding ${list}:" >&2
    printf '%s\n' "${entries}" >&2
    printf '# Debian 12 source packages (toolchain/armv4t/deb-source.sh), mirrors of the deb entries.\n%s\n' \
      "${entries}" | ${sudo} tee "${list}" >/dev/null
  fi
  ${sudo} apt-get -o DPkg::Lock::Timeout=600 update -q >&2
  served || {
    echo "deb-source: apt serves no source package ${pkg}, even with ${list}" >&2
    exit 1
  }
fi

mkdir -p "${dir}"
cd "${dir}"
apt-get source -q "${pkg}" >&2
src="$(find . -mindepth 1 -maxdepth 1 -type d -name "${pkg}-*" | head -n 1)"
[[ -n "${src}" ]] || {
  echo "deb-source: apt-get source ${pkg} left no ${pkg}-* folder in ${dir}" >&2
  exit 1
}
(cd "${src}" && pwd)
