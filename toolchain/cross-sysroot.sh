#!/usr/bin/env bash
# Builds (or reuses) the armel sysroot of snake3's dependencies from Debian 12 packages, and
# prints its path on the last line of stdout.
#   toolchain/cross-sysroot.sh            -> ~/.cache/snake3/sysroot-armel-<hash>
#   SNAKE3_SYSROOT_CACHE=DIR toolchain/cross-sysroot.sh
#
# The sysroot lives outside the work tree (it survives the tree being laid anew) and is keyed
# by a hash of toolchain/sysroot-packages.txt and of this script: an unchanged package list
# reuses the sysroot in about a second; a changed one builds a new sysroot (about 15 s with
# mmdebstrap's extract variant; it unpacks packages, it runs no maintainer scripts).
#
# Two fixes after mmdebstrap:
#  1. rm -rf DIR/dev/*: mmdebstrap as root makes real device nodes; under `qemu-arm -L DIR`
#     /dev/ptmx would then resolve into the sysroot and posix_openpt() fails (ENODEV).
#  2. absolute symlinks become relative (libm.so -> /lib/arm-linux-gnueabi/libm.so.6 and the
#     like): Debian's cross-gcc happens to look in its own tree first, other toolchains and the
#     CMake finders resolve them on the host.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
list="$here/sysroot-packages.txt"
cache="${SNAKE3_SYSROOT_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/snake3}"

mapfile -t pkgs < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$' | sort -u)
hash="$( (printf '%s\n' "${pkgs[@]}"; cat "$0") | sha256sum | cut -c1-12)"
dir="$cache/sysroot-armel-$hash"

if [ -f "$dir/.snake3-sysroot-ok" ]; then
  echo "cross-sysroot: reusing $dir (package list unchanged)" >&2
  echo "$dir"
  exit 0
fi

command -v mmdebstrap >/dev/null || {
  echo "cross-sysroot: mmdebstrap missing (toolchain/install-cross-deps.sh)" >&2
  exit 1
}
mkdir -p "$cache"
tmp="$(mktemp -d "$cache/.sysroot-build.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
include="$(IFS=,; echo "${pkgs[*]}")"
echo "cross-sysroot: building $dir from ${#pkgs[@]} packages" >&2
# Suite named `bookworm`, never `stable` (armel leaves stable with trixie). No mirror argument:
# the machine's own apt sources are used.
mmdebstrap --quiet --arch=armel --variant=extract --include="$include" bookworm "$tmp/root" >&2

# Fix 1: no device nodes in the sysroot.
rm -rf "${tmp:?}/root/dev/"*
# Fix 2: absolute symlinks -> relative ones inside the sysroot.
root="$tmp/root"
fixed=0
while IFS= read -r -d '' link; do
  target="$(readlink "$link")"
  case "$target" in
    /*)
      rel="$(realpath -s -m --relative-to="$(dirname "$link")" "$root$target")"
      ln -sfn "$rel" "$link"
      fixed=$((fixed + 1))
      ;;
  esac
done < <(find "$root/usr" "$root/etc" -type l -print0)
echo "cross-sysroot: made $fixed absolute symlinks relative" >&2
printf '%s\n' "${pkgs[@]}" >"$root/.snake3-packages"
touch "$root/.snake3-sysroot-ok"

# Publish atomically: a concurrent run either sees the whole sysroot or none.
if ! mv -T "$root" "$dir" 2>/dev/null; then
  [ -f "$dir/.snake3-sysroot-ok" ] || { echo "cross-sysroot: cannot publish $dir" >&2; exit 1; }
fi
# Older sysroots (another package list) are removed, keeping the cache to one tree.
for old in "$cache"/sysroot-armel-*; do
  [ "$old" = "$dir" ] || rm -rf "$old"
done
echo "cross-sysroot: ready, $(du -sh "$dir" | cut -f1)" >&2
echo "$dir"
