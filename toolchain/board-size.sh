#!/usr/bin/env bash
# The board binary's size, measured without the ARMv4T toolchain: Debian's armel cross compiler
# with the ARMv4T build's own flags (MinSizeRel, -march=armv4t -marm, -ffunction-sections
# -fdata-sections, --gc-sections, the termios serial backend, no plots, no tests), libstdc++ and
# libgcc linked static as on the board. Only the C library stays shared: what the proxy leaves
# out is uClibc-ng's static share, the same at every commit, so a change in the proxy's stripped
# size is the change on the board.
#
#   toolchain/board-size.sh [SOURCE_DIR [BUILD_DIR]]
#     SOURCE_DIR  the tree to measure (default: this checkout; any worktree of it, e.g. an older
#                 commit, for a before/after)
#     BUILD_DIR   default SOURCE_DIR/build-board-size
#   SNAKE3_BOARD_SIZE_BUDGET=N  exit 1 when the stripped snake3 is over N bytes
#
# Prints the stripped size of snake3 and its largest shares by library (text+data of the
# symbols nm attributes to each of our libraries' objects, after garbage collection).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
src="$(cd "${1:-$here}" && pwd)"
build="${2:-$src/build-board-size}"
jobs="${SNAKE3_JOBS:-$(nproc)}"
prefix=arm-linux-gnueabi-

"$here/toolchain/install-cross-deps.sh" >/dev/null
SNAKE3_SYSROOT="$("$here/toolchain/cross-sysroot.sh" | tail -n 1)"
export SNAKE3_SYSROOT

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$src" -B "$build" -G Ninja --log-level=WARNING \
  -DCMAKE_TOOLCHAIN_FILE="$src/toolchain/arm-linux-gnueabi.cmake" \
  -DSNAKE3_CPU_FLAGS="-march=armv4t -mtune=arm920t -marm -ffunction-sections -fdata-sections" \
  -DCMAKE_BUILD_TYPE=MinSizeRel \
  -DCMAKE_EXE_LINKER_FLAGS="-Wl,--gc-sections -static-libstdc++ -static-libgcc -Wl,-Map=$build/snake3.map" \
  -DSNAKE3_SERIAL_BACKEND=termios -DSNAKE3_WITH_PLOT=OFF -DSNAKE3_BUILD_TESTS=OFF \
  -DSNAKE3_BUILD_BENCHMARKS=OFF -DSNAKE3_BUILD_FUZZERS=OFF -DSNAKE3_SOFTFLOAT_PROBE=OFF \
  "${launcher[@]}" >/dev/null
cmake --build "$build" -j "$jobs" --target snake3 >/dev/null

bin="$build/bin/snake3"
stripped="$build/snake3.stripped"
"${prefix}strip" -o "$stripped" "$bin"
size=$(stat -c %s "$stripped")
printf 'snake3 (armel proxy of the ARMv4T build, stripped): %d bytes (%.2f MiB)\n' \
  "$size" "$(echo "$size / 1048576" | bc -l)"

# Attribution: each input section's size to the archive its object came from (the link map;
# only snake3 is linked in this build directory, so the map is its own).
map="$build/snake3.map"
if [[ -f "$map" ]]; then
  python3 - "$map" <<'PY'
import collections, re, sys
# Input sections as GNU ld's map lists them after garbage collection: " .text.name 0xADDR 0xSIZE
# object", the object on the next line when the section's name is long.
share = collections.Counter()
pending = False
sec = re.compile(r"^ \.(text|rodata|data|ARM\.extab|ARM\.exidx|init_array|bss)\S*")
with open(sys.argv[1], errors="replace") as f:
    in_discarded = True
    for line in f:
        if line.startswith("Memory map") or line.startswith("Linker script and memory map"):
            in_discarded = False
        if in_discarded:
            continue
        parts = line.split()
        if sec.match(line):
            if len(parts) >= 4 and parts[1].startswith("0x"):
                size, obj = int(parts[2], 16), parts[3]
            else:
                pending = len(parts) == 1
                continue
        elif pending and len(parts) >= 3 and parts[0].startswith("0x"):
            size, obj = int(parts[1], 16), parts[2]
            pending = False
        else:
            pending = False
            continue
        if size == 0 or obj.startswith("*"):
            continue
        m = re.search(r"([^/]+\.a)\(", obj)
        if m:
            lib = m.group(1)
        elif "CMakeFiles/" in obj:
            lib = obj.split("CMakeFiles/")[1].split(".dir")[0]
        else:
            lib = obj.rsplit("/", 1)[-1]
        share[lib] += size
for lib, size in share.most_common(15):
    print(f"  {size:10d}  {lib}")
PY
fi

if [[ -n "${SNAKE3_BOARD_SIZE_BUDGET:-}" && "$size" -gt "$SNAKE3_BOARD_SIZE_BUDGET" ]]; then
  echo "board-size: snake3 is $size bytes, over the budget of $SNAKE3_BOARD_SIZE_BUDGET" >&2
  exit 1
fi
