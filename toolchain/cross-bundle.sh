#!/usr/bin/env bash
# Packs the Mini2440 bundle (CPack TGZ of the cross build) and proves it self-contained: it is
# unpacked into an empty folder and run there under qemu-arm with no -L to the build sysroot,
# with the loader's trace checked so that every shared object comes from the bundle.
# Prints the figures: stripped binary size, bundle size (packed and unpacked).
#   toolchain/cross-bundle.sh [BUILD_DIR]     default build-cross (after toolchain/cross-build.sh)
# Leaves the archive in BUILD_DIR/package/ and the unpacked copy in BUILD_DIR/bundle-check/
# (toolchain/cross-sim-run.sh --bundle runs the gait from there).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-cross}"
cpu="${SNAKE3_QEMU_CPU:-pxa250}"
[ -f "$build/CPackConfig.cmake" ] || { echo "cross-bundle: no $build/CPackConfig.cmake" >&2; exit 2; }

rm -rf "$build/package"
cpack --config "$build/CPackConfig.cmake" -B "$build/package" >"$build/cpack.log" 2>&1 || {
  cat "$build/cpack.log" >&2
  exit 1
}
archive="$(ls "$build"/package/*.tar.gz)"
check="$(realpath -m "$build/bundle-check")"
rm -rf "$check" && mkdir -p "$check"
tar xzf "$archive" -C "$check"
top="$(cd "$check"/* && pwd)"

fail() { echo "cross-bundle: FAIL: $*" >&2; exit 1; }
[ -x "$top/snake3" ] || fail "no launcher in the bundle"
[ -f "$top/bin/snake3" ] || fail "no bin/snake3 in the bundle"
file -b "$top/bin/snake3" | grep -q 'ARM, EABI5' || fail "bin/snake3 is not an ARM EABI binary"
file -b "$top/bin/snake3" | grep -q 'not stripped' && fail "bin/snake3 is not stripped"
ls "$top"/etc/snake3/*.yaml >/dev/null 2>&1 || fail "no configuration in etc/snake3/"
[ -x "$top/etc/init.d/S90snake3" ] || fail "no init script"
sh -n "$top/etc/init.d/S90snake3" || fail "init script does not parse"

# Run it from the empty folder: no -L, so nothing can come from the build sysroot. glibc's loader
# lists each object it initialises: all of them must be inside the bundle.
out="$(cd "$check" && SNAKE3_EXEC_PREFIX="qemu-arm -cpu $cpu -E LD_DEBUG=libs" "$top/snake3" --version 2>"$check/ld-debug.log")" ||
  { cat "$check/ld-debug.log" >&2; fail "the bundle does not run under qemu-arm without -L"; }
echo "cross-bundle: $out"
grep -q '^snake3 ' <<<"$out" || fail "unexpected --version output: $out"
inits="$(sed -n 's/.*calling init: //p' "$check/ld-debug.log")"
[ -n "$inits" ] || fail "no loader trace (LD_DEBUG)"
outside="$(grep -v "^$top/lib/" <<<"$inits" || true)"
[ -z "$outside" ] || fail "objects loaded from outside the bundle: $outside"
(cd "$check" && SNAKE3_EXEC_PREFIX="qemu-arm -cpu $cpu" "$top/snake3" --help >/dev/null) ||
  fail "snake3 --help from the bundle"

bin_bytes=$(stat -c %s "$top/bin/snake3")
tgz_bytes=$(stat -c %s "$archive")
tree_kib=$(du -sk "$top" | cut -f1)
libs=$(find "$top/lib" -type f | wc -l)
echo "cross-bundle: self-contained ($(wc -l <<<"$inits") shared objects, all from the bundle's lib/)"
echo "cross-bundle: stripped bin/snake3 $bin_bytes bytes ($((bin_bytes / 1024)) KiB);" \
  "$(basename "$archive") $tgz_bytes bytes ($((tgz_bytes / 1024)) KiB); unpacked $tree_kib KiB," \
  "$libs files in lib/"
