#!/usr/bin/env bash
# The firmware on a real ARM kernel: Debian 12's armmp kernel (Linux 6.1, armhf) boots under
# qemu-system-arm on the emulated Versatile Express A9 board, whose UARTs are PL011s driven by
# the kernel's amba-pl011 driver, with an initramfs of busybox-static, the ARM snake3 (the static
# ARMv4T build when its toolchain is cached, else the armel bundle), configs/mini2440.yaml and
# firmware/deploy/S90snake3 under BusyBox init. The guest's second UART (ttyAMA1) is wired to
# the host's dxl-sim pty; qemu's user-mode network forwards a loopback port to the console's 8080.
#
# Boot 1: the init script starts `snake3 run --http 0.0.0.0:8080`; the guest checks its
# start-up log (SCHED_FIFO and mlockall granted, "native UART", the rate the UART driver reports)
# and that a second `snake3 relax` exits 5; the host reads /api/state through the forwarded port
# and checks that the goals change on dxl-sim's side; then `S90snake3 stop` in the guest, and the
# summary must say the robot came to rest. Boot 2: the gait runs with its telemetry on an SD
# card image (ext2, mounted -o sync) and the host kills the machine mid-gait (a power cut); the
# file must then hold whole rows only.
#   toolchain/system-test.sh            needs build/bin/dxl-sim and the ARM build (below)
# Installs what it needs from Debian (qemu-system-arm, mmdebstrap, ...); when that cannot be
# done it prints one line and exits 0 (skipped). Kernel and BusyBox are unpacked once into
# ~/.cache/snake3/system-test. Exit 1 when a check fails.
set -euo pipefail
cd "$(dirname "$0")/.."
. toolchain/armv4t/env.sh
t0=$SECONDS
say() { printf 'system-test: %s (%d s)\n' "$*" $((SECONDS - t0)); }
skip() { echo "system-test: skipped: $*"; exit 0; }

packages=(qemu-system-arm mmdebstrap cpio curl e2fsprogs kmod)
toolchain/apt-install.sh system-test "${packages[@]}" >/dev/null 2>&1 ||
  skip "cannot install ${packages[*]}"
for tool in qemu-system-arm mmdebstrap cpio curl mke2fs debugfs; do
  command -v "$tool" >/dev/null || skip "no $tool after installing ${packages[*]}"
done

sim=build/bin/dxl-sim
[ -x "$sim" ] || { echo "system-test: no $sim (build the host preset first)" >&2; exit 2; }

# The firmware: the static ARMv4T build, else the armel bundle (toolchain/cross-bundle.sh).
if [ -f "$SNAKE3_ARMV4T_STAMP" ] && [ -x build-armv4t/bin/snake3 ]; then
  firmware="static ARMv4T build-armv4t/bin/snake3"
  fw_kind=static
else
  # The bundle as toolchain/cross-bundle.sh unpacked it, else the cross build's install tree
  # (cmake --install: the same files CPack packs, without building every target first).
  bundle="$(ls -d "$PWD"/build-cross/bundle-check/*/ 2>/dev/null | head -n 1 || true)"
  if [ -z "$bundle" ]; then
    [ -x build-cross/bin/snake3 ] || { echo "system-test: no ARM build: run toolchain/cross-build.sh (or build the ARMv4T toolchain)" >&2; exit 2; }
    bundle="$PWD/build-cross/system-test-bundle"
    rm -rf "$bundle"
    # (the install rules also name the cross dxl-sim, which the bundle then leaves out)
    cmake --build build-cross --target snake3 dxl-sim >build-cross/system-test-install.log 2>&1 &&
      cmake --install build-cross --prefix "$bundle" --strip >>build-cross/system-test-install.log 2>&1 ||
      { cat build-cross/system-test-install.log >&2; exit 2; }
    rm -f "$bundle/bin/dxl-sim"
  fi
  firmware="armel bundle ${bundle#"$PWD"/}"
  fw_kind=bundle
fi

# Kernel (armhf: Debian's armel kernels are for boards qemu does not emulate) and BusyBox
# (armel, static), unpacked from Debian's packages without running their scripts.
cache="${XDG_CACHE_HOME:-$HOME/.cache}/snake3/system-test"
mkdir -p "$cache"
unpack() {  # unpack DIR ARCH PACKAGE
  [ -f "$1/.ok" ] && return 0
  rm -rf "$1.tmp"
  mmdebstrap --quiet --arch="$2" --variant=extract --include="$3" bookworm "$1.tmp" >/dev/null 2>&1 ||
    return 1
  touch "$1.tmp/.ok"
  rm -rf "$1" && mv "$1.tmp" "$1"
}
unpack "$cache/kernel" armhf linux-image-armmp || skip "cannot unpack linux-image-armmp (armhf)"
unpack "$cache/busybox" armel busybox-static || skip "cannot unpack busybox-static (armel)"
kroot="$cache/kernel"
kver="$(basename "$(ls -d "$kroot"/lib/modules/*-armmp | head -n 1)")"
vmlinuz="$kroot/boot/vmlinuz-$kver"
dtb="$kroot/usr/lib/linux-image-$kver/vexpress-v2p-ca9.dtb"
[ -f "$vmlinuz" ] && [ -f "$dtb" ] || skip "no kernel or device tree in $kroot"
say "kernel $kver (Debian linux-image-armmp), board vexpress-a9 (qemu $(qemu-system-arm --version | sed -n '1s/.*version \([^ ]*\).*/\1/p')), firmware: $firmware"

work="$(mktemp -d)"
sim_pid="" qemu_pid="" cat_pid=""
cleanup() {
  for p in $qemu_pid $cat_pid $sim_pid; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

# --- the initramfs -------------------------------------------------------------------------------
root="$work/root"
mkdir -p "$root"/{bin,sbin,etc/init.d,etc/default,proc,sys,dev,tmp,var/log,var/run,lib/modules,opt,systest,root}
cp "$cache/busybox/bin/busybox" "$root/bin/busybox"
for applet in $(qemu-arm "$root/bin/busybox" --list 2>/dev/null || true); do
  [ "$applet" = busybox ] || ln -sf /bin/busybox "$root/bin/$applet"
done
# (-L: the link is the guest's; /bin/busybox need not exist on the host)
[ -L "$root/bin/sh" ] || skip "cannot list BusyBox's applets (qemu-arm missing: toolchain/install-cross-deps.sh)"
ln -sf /bin/busybox "$root/init"
ln -sf /bin/busybox "$root/sbin/init"
cp toolchain/system-test/inittab "$root/etc/inittab"
cp toolchain/system-test/rcS toolchain/system-test/rcK "$root/etc/init.d/"
cp toolchain/system-test/guest-checks.sh "$root/systest/"
# old-kernel: the seccomp filter of Linux 2.6.32's call table (old-kernel.c), static, for ARM.
command -v arm-linux-gnueabi-gcc >/dev/null || skip "no arm-linux-gnueabi-gcc (toolchain/install-cross-deps.sh)"
awk 'BEGIN { printf "static const unsigned old_kernel_calls[] = {" }
     !/^#/ && $3 != "obsolete" { printf "%s%s", sep, $1; sep = ", " } END { print "};" }' \
  toolchain/syscalls/linux-2.6.32-arm-eabi.txt >"$work/old_kernel_calls.h"
arm-linux-gnueabi-gcc -static -O2 -Wall -Wextra -Werror -I"$work" \
  -o "$root/systest/old-kernel" toolchain/system-test/old-kernel.c
echo "root:x:0:0:root:/root:/bin/sh" >"$root/etc/passwd"
echo "root:x:0:" >"$root/etc/group"

# Kernel modules: the network card (SMSC LAN9118), the SD card slot (PL180 MMCI) and ext2 (by
# ext4, which asks for crc32c at mount time), with what they depend on, loaded in that order by rcS.
modules="$kroot/lib/modules/$kver"
[ -f "$modules/modules.dep" ] || depmod -b "$kroot" "$kver"
order=()
add_module() {  # add_module PATH (relative to $modules), after its dependencies
  local m="$1" d
  for o in "${order[@]}"; do [ "$o" = "$m" ] && return 0; done
  for d in $(sed -n "s|^$m: *||p" "$modules/modules.dep"); do add_module "$d"; done
  order+=("$m")
}
for want in smsc911x armmmci crc32c_generic ext4; do
  path="$(grep -o "^[^:]*/$want\.ko[^:]*" "$modules/modules.dep" | head -n 1)"
  [ -n "$path" ] || skip "module $want not in $kver"
  add_module "$path"
done
for m in "${order[@]}"; do
  mkdir -p "$root/lib/modules/$(dirname "$m")"
  cp "$modules/$m" "$root/lib/modules/$m"
done
printf '%s\n' "${order[@]}" >"$root/lib/modules/load.order"

# The firmware, laid out as the deploy bundle (launcher, bin/, lib/, etc/snake3/), and its init
# script with the board's settings file.
fw="$root/opt/snake3"
if [ "$fw_kind" = bundle ]; then
  cp -a "${bundle%/}" "$fw"
else
  mkdir -p "$fw/bin" "$fw/etc/snake3"
  cp build-armv4t/bin/snake3 "$fw/bin/"
  sed 's/@SNAKE3_LOADER@//' firmware/deploy/snake3.in >"$fw/snake3"
  chmod +x "$fw/snake3"
  cp configs/*.yaml "$fw/etc/snake3/"
fi
[ -f "$fw/etc/snake3/mini2440.yaml" ] || { echo "system-test: the bundle has no etc/snake3/mini2440.yaml" >&2; exit 2; }
cp firmware/deploy/S90snake3 "$root/etc/init.d/S90snake3"
# A pty and an emulated UART answer later than a servo on the board: the pty tests' margins.
cat >"$root/etc/default/snake3" <<'EOF'
SNAKE3_HOME=/opt/snake3
SNAKE3_PORT=/dev/ttyAMA1
SNAKE3_LOG=/var/log/snake3.log
SNAKE3_TELEMETRY=/var/log/snake3-telemetry.csv
SNAKE3_ARGS="--http 0.0.0.0:8080 --set bus.reply_margin_us=50000 --set loop.missed_deadline_budget=100000"
EOF
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) >"$work/initramfs.gz"
say "initramfs $(($(stat -c %s "$work/initramfs.gz") / 1024)) KiB (${#order[@]} modules)"

# --- one boot ------------------------------------------------------------------------------------
http_port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
. toolchain/dxl-sim-pty.sh
pty=""  # set by start_dxl_sim
disk="$work/sd.img"

boot() {  # boot MODE: qemu in the background, console in $work/console-MODE.log
  local mode="$1"
  # A blank SD card each boot: nothing of the other boot's log or telemetry is read by mistake.
  rm -f "$disk"
  truncate -s 16M "$disk"
  mke2fs -q -t ext2 -F "$disk"
  rm -f "$work/con.in" "$work/con.out"
  mkfifo "$work/con.in" "$work/con.out"
  start_dxl_sim system-test "$work/sim-$mode.out" "$work/sim-$mode.err" -- \
    "$sim" --ids 1-8 --baud 6 --log "$work/sim-$mode.log"
  QEMU_AUDIO_DRV=none qemu-system-arm -M vexpress-a9 -m 256 -display none -no-reboot \
    -kernel "$vmlinuz" -dtb "$dtb" -initrd "$work/initramfs.gz" \
    -append "console=ttyAMA0 quiet systest=$mode" \
    -serial "pipe:$work/con" -serial "$pty" \
    -nic "user,model=lan9118,hostfwd=tcp:127.0.0.1:$http_port-:8080" \
    -drive "if=sd,format=raw,file=$disk" >"$work/qemu-$mode.log" 2>&1 &
  qemu_pid=$!
  exec 3>"$work/con.in"
  cat "$work/con.out" >"$work/console-$mode.log" &
  cat_pid=$!
}
wait_console() {  # wait_console MODE PATTERN SECONDS
  local i=0
  while ! grep -q -e "$2" "$work/console-$1.log" 2>/dev/null; do
    kill -0 "$qemu_pid" 2>/dev/null || return 1
    [ "$i" -ge $(($3 * 2)) ] && return 1
    sleep 0.5
    i=$((i + 1))
  done
}
end_boot() {
  exec 3>&-
  for p in $qemu_pid $cat_pid $sim_pid; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
  qemu_pid="" cat_pid="" sim_pid=""
}
results=()
result() { results+=("$1: $2"); printf '  %-22s %s\n' "$1" "$2"; }
failed=0
fail_if() { [ "$2" = ok ] || failed=1; result "$1" "$2${3:+ ($3)}"; }

# --- boot 1: start, checks, the host's view, stop ------------------------------------------------
boot check
tb=$SECONDS
if ! wait_console check 'SYSTEST \(ready\|done\)' 600; then
  say "boot 1: the guest never got ready; console:"
  tail -n 40 "$work/console-check.log" >&2
  cat "$work/qemu-check.log" >&2
  exit 1
fi
say "boot 1: guest ready after $((SECONDS - tb)) s"
state="$(curl -fsS --max-time 10 "http://127.0.0.1:$http_port/api/state" || true)"
if [ -n "$state" ] && python3 -c 'import json,sys; json.loads(sys.argv[1])' "$state" 2>/dev/null; then
  fail_if "host /api/state" ok "${#state} bytes of JSON through the forwarded port"
else
  fail_if "host /api/state" FAIL "${state:-no answer}"
fi
# Goals on dxl-sim's side: the GOAL_POSITION payloads of the SYNC_WRITEs it received.
sleep 2
goals="$(grep -c 'SYNC_WRITE' "$work/sim-check.log" || true)"
distinct="$(grep 'SYNC_WRITE' "$work/sim-check.log" | awk '{ $1 = ""; print }' | sort -u | wc -l)"
if [ "$distinct" -ge 10 ]; then
  fail_if "goals change (dxl-sim)" ok "$goals SYNC_WRITEs, $distinct distinct"
else
  fail_if "goals change (dxl-sim)" FAIL "$goals SYNC_WRITEs, $distinct distinct"
fi
echo stop >&3
wait_console check 'SYSTEST done' 120 || true
while read -r line; do
  name="${line#SYSTEST check }"
  name="${name%%:*}"
  verdict="${line#*: }"
  fail_if "guest $name" "${verdict%% *}" "$(sed -n 's/^[a-zA-Z]* (\(.*\))$/\1/p' <<<"$verdict")"
done < <(grep -a '^SYSTEST check ' "$work/console-check.log" | tr -d '\r')
grep -q 'SYSTEST done' "$work/console-check.log" || fail_if "guest finished" FAIL "no 'done' on the console"
for _ in $(seq 60); do kill -0 "$qemu_pid" 2>/dev/null || break; sleep 0.5; done
end_boot
say "boot 1 done"

# --- boot 2: power cut mid-gait ------------------------------------------------------------------
boot poweroff
tb=$SECONDS
if wait_console poweroff 'SYSTEST mid-gait' 600; then
  kill -KILL "$qemu_pid"
  wait "$qemu_pid" 2>/dev/null || true
  qemu_pid=""
  end_boot
  debugfs -R "cat /snake3-telemetry.csv" "$disk" >"$work/telemetry.csv" 2>/dev/null
  check="$(python3 - "$work/telemetry.csv" <<'EOF'
import sys
data = open(sys.argv[1], "rb").read()
lines = data.split(b"\n")
head = lines[0].split(b",")
body, tail = lines[1:-1], lines[-1]
bad = [i for i, l in enumerate(body, 2) if len(l.split(b",")) != len(head)]
whole = data.endswith(b"\n")
last = "whole" if whole else "cut: " + repr(tail[:40])
if not whole or bad or not body or not head[0] == b"t":
    print(f"FAIL {len(body)} rows, last line {last}, {len(bad)} rows of the wrong width")
else:
    print(f"ok {len(body)} whole rows of {len(head)} columns, the file ends with a row's newline")
EOF
)"
  fail_if "power cut: telemetry" "${check%% *}" "${check#* }, power cut $((SECONDS - tb)) s after boot"
else
  end_boot
  fail_if "power cut: telemetry" FAIL "the gait never ran: $(tail -n 3 "$work/console-poweroff.log" | tr '\n' ' ')"
fi

say "$([ "$failed" -eq 0 ] && echo passed || echo FAILED): kernel $kver on qemu vexpress-a9, $firmware"
[ "$failed" -eq 0 ]
