#!/bin/sh
# Runs once on the guest's console after rcS (toolchain/system-test.sh reads the console).
# systest=check on the kernel command line: what the firmware's start-up log says it got, a
# second snake3 refused, then (when the host has read the console and the simulator) the init
# script's stop and the summary. systest=poweroff: the gait runs until the host cuts the power.
# Every result is one line "SYSTEST check NAME: ok|FAIL (detail)"; the host greps them.
. /etc/default/snake3
# The configuration S90snake3 runs when the settings file names none: the board profile.
SNAKE3_CONFIG=${SNAKE3_CONFIG:-$SNAKE3_HOME/etc/snake3/mini2440.yaml}
LOG=$SNAKE3_LOG
TEL=$SNAKE3_TELEMETRY
mode=$(sed -n 's/.*systest=\([a-z]*\).*/\1/p' /proc/cmdline)
say() { echo "SYSTEST $*"; }
has() { printf '%s\n' "$2" | grep -q -e "$1"; }  # has PATTERN TEXT
check() {  # check NAME DETAIL CONDITION...
  name=$1 detail=$2
  shift 2
  if "$@"; then say "check $name: ok ($detail)"; else say "check $name: FAIL ($detail)"; fi
}

# The gait has begun when the loop states its wire budget (or that full feedback does not fit).
i=0
while ! grep -q -e 'wire budget' -e 'full feedback needs' "$LOG" 2>/dev/null; do
  if [ "$i" -ge 600 ] || ! /etc/init.d/S90snake3 status >/dev/null; then
    say "check gait-started: FAIL (no loop after $((i / 2)) s)"
    sed 's/^/SYSTEST log: /' "$LOG"
    say "done"
    exit 1
  fi
  sleep 0.5
  i=$((i + 1))
done
say "check gait-started: ok (after $((i / 2)) s)"

if [ "$mode" = poweroff ]; then
  # Two seconds of rows at least, then the host kills the machine in the middle of the gait.
  i=0
  while [ "$(wc -l <"$TEL")" -lt 200 ] && [ "$i" -lt 600 ]; do sleep 0.5; i=$((i + 1)); done
  say "mid-gait rows=$(wc -l <"$TEL")"
  while :; do sleep 1; done
fi

line=$(grep -m1 'loop thread:' "$LOG")
check realtime "${line#*loop thread: }" \
  has 'SCHED_FIFO priority [0-9]*; memory locked' "$line"
line=$(grep -m1 "port $SNAKE3_PORT:" "$LOG")
check port-kind "${line#*port }" has ': native UART' "$line"
line=$(grep -m1 'baud: requested' "$LOG")
requested=$(echo "$line" | sed -n 's/.*requested \([0-9]*\),.*/\1/p')
reported=$(echo "$line" | sed -n 's/.*driver reports \([0-9]*\).*/\1/p')
check uart-rate "requested ${requested:-?}, the PL011 driver reports ${reported:-nothing}" \
  test -n "$reported" -a "${reported:-0}" -gt 0
out=$("$SNAKE3_HOME/snake3" relax --config "$SNAKE3_CONFIG" --port "$SNAKE3_PORT" 2>&1)
rc=$?
busy() { [ "$rc" -eq 5 ] && has 'port busy' "$out"; }
check exclusive "a second snake3 relax: exit $rc, $(echo "$out" | tail -n 1)" busy

# The host reads /api/state and the simulator's log now; it answers "stop" on the console.
say ready
read -r answer
say "host says: $answer"
stop_out=$(/etc/init.d/S90snake3 stop 2>&1)
stopped() { ! /etc/init.d/S90snake3 status >/dev/null; }
check init-stop "$(echo "$stop_out" | tr '\n' ' ')" stopped
line=$(grep -m1 'stopped by signal' "$LOG")
check summary-at-rest "${line:-no outcome in the log}" has 'stopped by signal, at rest' "$line"
rows=$(($(wc -l <"$TEL") - 1))
check telemetry "$rows rows" test "$rows" -gt 0
sed 's/^/SYSTEST log: /' "$LOG"

# The old kernel's system calls: the same firmware with every call Linux 2.6.32 lacks made to
# fail with ENOSYS (old-kernel, a seccomp filter), so each fallback on ENOSYS runs for real.
if [ -x "$SNAKE3_HOME/lib/ld-linux.so.3" ]; then
  fw="$SNAKE3_HOME/lib/ld-linux.so.3 --library-path $SNAKE3_HOME/lib $SNAKE3_HOME/bin/snake3"
else
  fw="$SNAKE3_HOME/bin/snake3"
fi
margins="--set bus.reply_margin_us=50000 --set loop.missed_deadline_budget=100000"
old() {  # old NAME EXPECTED_EXIT ARGS...: one command under the 2.6.32 call table
  name=$1 want=$2
  shift 2
  # shellcheck disable=SC2086  # $fw is the loader and its arguments
  out=$(/systest/old-kernel $fw "$@" 2>&1)
  rc=$?
  last=$(echo "$out" | grep -v '^\[' | tail -n 1)
  [ -n "$last" ] || last=$(echo "$out" | tail -n 1)
  check "2.6.32-$name" "exit $rc: $last" test "$rc" -eq "$want"
}
# shellcheck disable=SC2086
old run 0 run --config "$SNAKE3_CONFIG" --port "$SNAKE3_PORT" $margins --duration 2 \
  --set gait.ramp=0.5 --telemetry /tmp/old.csv
old scan 0 scan --port "$SNAKE3_PORT" --baud 285714 --ids 1-8 --margin-us 50000
# shellcheck disable=SC2086
old relax 0 relax --config "$SNAKE3_CONFIG" --port "$SNAKE3_PORT" $margins
/systest/old-kernel $fw run --config "$SNAKE3_CONFIG" --sim --realtime --duration 6 --no-rt \
  --http 127.0.0.1:8081 --telemetry /tmp/old-http.csv >/tmp/old-http.log 2>&1 &
http_pid=$!
state=""
i=0
while [ -z "$state" ] && [ "$i" -lt 60 ]; do
  sleep 0.5
  state=$(wget -q -O - http://127.0.0.1:8081/api/state 2>/dev/null)
  i=$((i + 1))
done
wait "$http_pid"
rc=$?
check 2.6.32-http "exit $rc, /api/state ${#state} bytes$([ "$rc" -eq 0 ] || echo ": $(grep -v '^\[I\]' /tmp/old-http.log | tail -n 2 | tr '\n' ' ')")" \
  test "$rc" -eq 0 -a -n "$state"
say "done"
sync
umount /var/log
poweroff -f
