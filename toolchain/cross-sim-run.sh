#!/usr/bin/env bash
# The emulated integration run: the cross-built snake3 under qemu-arm drives a host dxl-sim (the
# virtual AX-12 chain behind a pty) through a short gait, as on the board with a real chain.
# Checks the exit code and the telemetry, and prints the firmware's peak resident memory.
#   toolchain/cross-sim-run.sh [--bundle] [--host] [--softfloat] [--duration S]
#     (default)   build-cross/bin/snake3 under qemu-arm -L <sysroot>
#     --bundle    the unpacked bundle (toolchain/cross-bundle.sh) under qemu-arm, no -L
#     --host      build/bin/snake3 natively, for the host figures
#     --softfloat also the per-tick soft-float count of Robot::tick against dxl-sim
#                 (build-cross/bin/snake3-softfloat-probe tick: the simulator is out of process)
# Needs the host build's build/bin/dxl-sim (toolchain/test.sh builds it).
# SNAKE3_DXL_SIM_ARGS: extra dxl-sim arguments; SNAKE3_RUN_CONFIG: the robot configuration.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=cross softfloat=0 duration=5  # >= 2 x gait.ramp (2 s in fum-snake3.yaml)
while [ $# -gt 0 ]; do
  case "$1" in
    --bundle) mode=bundle ;;
    --host) mode=host ;;
    --softfloat) softfloat=1 ;;
    --duration) duration="$2"; shift ;;
    *) echo "usage: $0 [--bundle|--host] [--softfloat] [--duration S]" >&2; exit 2 ;;
  esac
  shift
done
cpu="${SNAKE3_QEMU_CPU:-pxa250}"
config="${SNAKE3_RUN_CONFIG:-configs/fum-snake3.yaml}"
sim=build/bin/dxl-sim
[ -x "$sim" ] || { echo "cross-sim-run: no $sim (build the host preset first)" >&2; exit 2; }
[ -f "$config" ] || { echo "cross-sim-run: no configuration $config" >&2; exit 2; }
config="$(realpath "$config")"
work="$(mktemp -d)"
sim_pid=""
cleanup() {
  if [ -n "$sim_pid" ]; then kill "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

sysroot() { sed -n 's/^SNAKE3_SYSROOT:PATH=//p' build-cross/CMakeCache.txt; }
case "$mode" in
  cross) runner=(qemu-arm -cpu "$cpu" -L "$(sysroot)" build-cross/bin/snake3) ;;
  bundle)
    top="$(ls -d "$PWD"/build-cross/bundle-check/*/ 2>/dev/null | head -n 1)"
    [ -n "$top" ] || { echo "cross-sim-run: no unpacked bundle (toolchain/cross-bundle.sh)" >&2; exit 2; }
    export SNAKE3_EXEC_PREFIX="qemu-arm -cpu $cpu"
    runner=("${top%/}/snake3") ;;
  host) runner=(build/bin/snake3) ;;
esac

# dxl-sim: the first line of its stdout is the pty slave the firmware opens.
start_sim() {
  # shellcheck disable=SC2086  # a list of arguments
  "$sim" ${SNAKE3_DXL_SIM_ARGS:-} >"$work/sim.out" 2>"$work/sim.err" &
  sim_pid=$!
  for _ in $(seq 100); do
    pty="$(head -n 1 "$work/sim.out" 2>/dev/null || true)"
    [ -n "$pty" ] && [ -e "$pty" ] && return 0
    kill -0 "$sim_pid" 2>/dev/null || break
    sleep 0.1
  done
  cat "$work/sim.err" >&2
  echo "cross-sim-run: dxl-sim gave no pty" >&2
  exit 1
}
stop_sim() {
  kill "$sim_pid" 2>/dev/null || true
  wait "$sim_pid" 2>/dev/null || true
  sim_pid=""
}

start_sim
echo "cross-sim-run: $mode snake3 against dxl-sim on $pty, $duration s of gait"
rc=0
# qemu 7.2 reads back 0 for any baud above 460800 on a tty: the firmware must not treat that as
# an error (arm9-cross.md); the bus still carries data, which is what this run checks.
# A pty is not a UART: on a loaded 2-core host (and doubly under emulation) its reader wakes
# milliseconds late, so the reply margin and the missed-deadline budget are those of the pty
# tests (tests/firmware/test_cli_pty.cpp), and an emulated tick may take longer than the default
# loop.max_stall_s (raised to its 10 s limit); this run proves the bytes and the exit code, the
# wire timing is proved by the host suite and on the board.
/usr/bin/time -f '%M %e' -o "$work/time" "${runner[@]}" run --config "$config" --port "$pty" \
  --duration "$duration" --telemetry "$work/telemetry.csv" --no-rt \
  --set bus.reply_margin_us=20000 --set loop.missed_deadline_budget=100000 \
  --set loop.max_stall_s=10 >"$work/stdout" 2>"$work/stderr" || rc=$?
stop_sim
cat "$work/stdout"
if [ "$rc" -ne 0 ]; then
  tail -n 30 "$work/stderr" >&2
  echo "cross-sim-run: FAIL: snake3 run exited $rc" >&2
  exit 1
fi
# Telemetry: a header and one row a tick; the gait must have run for most of the duration.
rate="$(awk -F': *' '/^ *rate_hz:/ { print $2 + 0; exit }' "$config")"
rate="${rate:-100}"
rows=$(($(wc -l <"$work/telemetry.csv") - 1))
need=$(awk -v r="$rate" -v d="$duration" 'BEGIN { printf "%d", r * d * 0.8 }')
if [ "$rows" -lt "$need" ]; then
  echo "cross-sim-run: FAIL: $rows telemetry rows, expected at least $need ($duration s at $rate Hz)" >&2
  exit 1
fi
head -n 1 "$work/telemetry.csv" | grep -q ',' || { echo "cross-sim-run: FAIL: telemetry has no CSV header" >&2; exit 1; }
read -r rss_kib wall_s <"$work/time"
note=""
if [ "$mode" != host ]; then
  # The qemu-arm process holds the emulator too: its peak for `snake3 --version` (loader,
  # libraries, no gait) is the baseline, and the difference is what the gait run added.
  /usr/bin/time -f '%M' -o "$work/time0" "${runner[@]}" --version >/dev/null 2>&1
  base_kib="$(cat "$work/time0")"
  note=" (qemu-arm process; --version alone: ${base_kib} KiB, so the gait adds $((rss_kib - base_kib)) KiB)"
fi
echo "cross-sim-run: $mode: exit 0, $rows telemetry rows, peak RSS ${rss_kib} KiB${note}, ${wall_s} s wall"

if [ "$softfloat" -eq 1 ]; then
  probe=build-cross/bin/snake3-softfloat-probe
  [ -x "$probe" ] || { echo "cross-sim-run: no $probe" >&2; exit 2; }
  start_sim
  # The counting wrappers slow the emulated tick down: this run counts calls, not time, so the
  # missed-deadline budget is lifted (a missed deadline would otherwise stop it as a fault).
  qemu-arm -cpu "$cpu" -L "$(sysroot)" "$probe" tick --config "$config" --port "$pty" \
    --ticks 300 --set bus.reply_margin_us=20000 --set loop.missed_deadline_budget=100000 \
    --set loop.max_stall_s=10 2>"$work/probe.err" || { cat "$work/probe.err" >&2; exit 1; }
  stop_sim
fi
