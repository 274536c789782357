#!/usr/bin/env bash
# Which system calls does the board's snake3 make, and does the Mini2440's old kernel have them?
# Runs the ARM snake3 under `qemu-arm -strace` through every device command (run on the
# in-process chain and on a port, run --http with the console read, scan, relax, set-id,
# set-baud, calibrate) against the host's dxl-sim, lists every distinct system call, and checks
# each one against the ARM EABI system calls of Linux 2.6.32
# (toolchain/syscalls/linux-2.6.32-arm-eabi.txt). A call 2.6.32 lacks passes only when
# toolchain/syscalls/fallbacks.txt names the fallback taken on ENOSYS and the test that forces it.
#   toolchain/check-syscalls.sh [--binary armv4t|armel] [--report FILE]
# The binary: the static ARMv4T build (build-armv4t/bin/snake3, toolchain/armv4t/) when its
# toolchain is cached, else the armel build (build-cross/bin/snake3, toolchain/cross-build.sh)
# with its sysroot. Needs the host build's build/bin/dxl-sim and qemu-user. Exit 0: every call
# exists in 2.6.32 or has a listed fallback; 1: one does not (named); 2: something is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
. toolchain/armv4t/env.sh
kind="" report=""
while [ $# -gt 0 ]; do
  case "$1" in
    --binary) kind="$2"; shift ;;
    --report) report="$2"; shift ;;
    *) echo "usage: $0 [--binary armv4t|armel] [--report FILE]" >&2; exit 2 ;;
  esac
  shift
done
if [ -z "$kind" ]; then
  if [ -f "$SNAKE3_ARMV4T_STAMP" ] && [ -x build-armv4t/bin/snake3 ]; then kind=armv4t; else kind=armel; fi
fi
table=toolchain/syscalls/linux-2.6.32-arm-eabi.txt
fallbacks=toolchain/syscalls/fallbacks.txt
sim=build/bin/dxl-sim
config="$PWD/configs/fum-snake3.yaml"
command -v qemu-arm >/dev/null || { echo "check-syscalls: no qemu-arm (toolchain/install-cross-deps.sh)" >&2; exit 2; }
[ -x "$sim" ] || { echo "check-syscalls: no $sim (build the host preset first)" >&2; exit 2; }
case "$kind" in
  armv4t)
    bin=build-armv4t/bin/snake3
    [ -x "$bin" ] || { echo "check-syscalls: no $bin (toolchain/armv4t/test-ti925t.sh)" >&2; exit 2; }
    qemu=(qemu-arm -cpu ti925t) ;;
  armel)
    bin=build-cross/bin/snake3
    [ -x "$bin" ] || { echo "check-syscalls: no $bin (toolchain/cross-build.sh)" >&2; exit 2; }
    sysroot="$(sed -n 's/^SNAKE3_SYSROOT:PATH=//p' build-cross/CMakeCache.txt)"
    [ -d "$sysroot" ] || { echo "check-syscalls: no armel sysroot $sysroot" >&2; exit 2; }
    qemu=(qemu-arm -cpu pxa250 -L "$sysroot") ;;
  *) echo "check-syscalls: --binary armv4t or armel, not '$kind'" >&2; exit 2 ;;
esac
bin="$(realpath "$bin")"

work="$(mktemp -d)"
sim_pid=""
cleanup() {
  if [ -n "$sim_pid" ]; then kill "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
. toolchain/dxl-sim-pty.sh
pty=""  # set by start_dxl_sim
stop_sim() {
  if [ -n "$sim_pid" ]; then kill "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; fi
  sim_pid=""
}

# Both ends are emulated or share a loaded host: the pty tests' reply margin and lateness budget.
margin=(--set bus.reply_margin_us=50000 --set loop.missed_deadline_budget=100000)
n=0
failed=0
# traced NAME EXPECTED_EXIT ARGS...: one snake3 command under qemu-arm -strace (the trace in
# its own file); fails the check when the exit code is not the expected one.
traced() {
  local name="$1" want="$2"
  shift 2
  n=$((n + 1))
  local rc=0
  "${qemu[@]}" -strace -D "$work/trace-$n-$name" "$bin" "$@" >"$work/out-$n" 2>"$work/err-$n" || rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "check-syscalls: FAIL: $name exited $rc, not $want:" >&2
    tail -n 5 "$work/err-$n" >&2
    failed=1
  fi
  printf '  %-34s exit %d\n' "$name" "$rc"
}

t0=$SECONDS
echo "check-syscalls: $kind $bin under ${qemu[*]:0:3} -strace"
traced "run --sim" 0 run --config "$config" --sim --duration 1 --set gait.ramp=0.25 --no-rt
start_dxl_sim check-syscalls "$work/sim.out" "$work/sim.err" -- "$sim" --ids 1-8 --follow-line-rate
traced "run --port (SCHED_FIFO, mlockall)" 0 run --config "$config" --port "$pty" "${margin[@]}" \
  --duration 1 --set gait.ramp=0.25 --rate 25 --telemetry "$work/run.csv"
traced "scan" 0 scan --port "$pty" --ids 1-8 --margin-us 50000
traced "relax" 0 relax --config "$config" --port "$pty" "${margin[@]}"
traced "set-id" 0 set-id --config "$config" --port "$pty" "${margin[@]}" --from 8 --to 9
traced "set-id (back)" 0 set-id --config "$config" --port "$pty" "${margin[@]}" --from 9 --to 8
cp "$config" "$work/calibrate.yaml"
traced "calibrate --write" 0 calibrate --config "$work/calibrate.yaml" --port "$pty" "${margin[@]}" \
  --yes --write
# Last: the chain stays at 57 600 (qemu-user cannot set a pty above 460 800 bps to come back).
traced "set-baud" 0 set-baud --config "$config" --port "$pty" "${margin[@]}" --to 57600
stop_sim

# The console: run --sim --realtime --http on a free loopback port, /api/state read while it runs
# (its token file goes beside the telemetry, in the scratch folder).
http_port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
n=$((n + 1))
"${qemu[@]}" -strace -D "$work/trace-$n-http" "$bin" run --config "$config" --sim --realtime \
  --duration 8 --no-rt --http "127.0.0.1:$http_port" --telemetry "$work/http.csv" \
  >"$work/out-http" 2>"$work/err-http" &
http_pid=$!
state=""
for _ in $(seq 150); do
  state="$(curl -fsS --max-time 2 "http://127.0.0.1:$http_port/api/state" 2>/dev/null || true)"
  [ -n "$state" ] && break
  sleep 0.2
done
http_rc=0
wait "$http_pid" || http_rc=$?
if [ -z "$state" ] || [ "$http_rc" -ne 0 ]; then
  echo "check-syscalls: FAIL: run --http: exit $http_rc, /api/state ${state:+read}${state:-never answered}" >&2
  tail -n 5 "$work/err-http" >&2
  failed=1
fi
printf '  %-34s exit %d, /api/state %s\n' "run --sim --http" "$http_rc" "${state:+read (${#state} bytes)}"

# Every distinct call: qemu prints "PID name(args) = result" (and "Unknown syscall N").
cat "$work"/trace-* | sed -n -E 's/^[0-9]+ ([a-z_0-9]+)\(.*/\1/p; s/^[0-9]+ Unknown syscall ([0-9]+).*/#\1/p' |
  sort | uniq -c | sort -k2 >"$work/calls"
[ -s "$work/calls" ] || { echo "check-syscalls: no system call in the traces" >&2; exit 2; }

out="${report:-$work/report}"
{
  echo "| system call | calls | Linux 2.6.32 (ARM EABI) |"
  echo "|---|---|---|"
} >"$out"
absent=0
while read -r count name; do
  row="$(awk -v c="$name" '$1 !~ /^#/ && $2 == c { print; exit }' "$table")"
  if [ -n "$row" ] && ! grep -q ' obsolete$' <<<"$row"; then
    verdict="yes ($(cut -d' ' -f1 <<<"$row"))"
  else
    fb="$(awk -v c="$name" 'index($0, c ": ") == 1 { print substr($0, length(c) + 3); exit }' "$fallbacks")"
    if [ -n "$fb" ]; then
      verdict="**no**; fallback: $fb"
    else
      verdict="**no, and no fallback listed**"
      absent=1
      echo "check-syscalls: FAIL: $name ($count calls) is not an ARM EABI call of Linux 2.6.32" >&2
    fi
  fi
  echo "| \`$name\` | $count | $verdict |" >>"$out"
done <"$work/calls"
cat "$out"
distinct=$(wc -l <"$work/calls")
total=$(awk '{ s += $1 } END { print s }' "$work/calls")
if [ "$failed" -ne 0 ] || [ "$absent" -ne 0 ]; then
  echo "check-syscalls: FAIL ($distinct distinct calls, $total in all, $((SECONDS - t0)) s)"
  exit 1
fi
echo "check-syscalls: ok: $distinct distinct system calls ($total in all) over $n commands, each" \
  "in Linux 2.6.32's ARM EABI table or with a listed fallback ($((SECONDS - t0)) s)"
