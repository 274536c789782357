#!/bin/sh
# firmware/deploy/S90snake3 in a temporary folder (its paths come from the environment): a pid
# file naming an unrelated process never gets it killed, a stale pid file is cleaned, a second
# start is refused, stop ends the firmware, and the firmware drops to SNAKE3_USER unless
# SNAKE3_AS_ROOT=yes. The bundle is a fake: bin/snake3 is a shell script that waits for SIGTERM.
# usage: test_init_script.sh PATH/TO/S90snake3
set -u
script=$1
T=$(mktemp -d)
chmod 755 "$T"
fail=0
others=""
cleanup() {
  for p in $others; do kill -KILL "$p" 2>/dev/null; done
  [ -r "$T/pid" ] && kill -KILL "$(cat "$T/pid")" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
check() {  # check DESCRIPTION COMMAND...
  what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
alive() { kill -0 "$1" 2>/dev/null; }

mkdir -p "$T/home/bin"
cat >"$T/home/snake3" <<'LAUNCHER'
#!/bin/sh
here=$(cd "$(dirname "$0")" && pwd)
exec "$here/bin/snake3" "$@"
LAUNCHER
cat >"$T/home/bin/snake3" <<'FIRMWARE'
#!/bin/sh
trap 'exit 0' TERM
sleep 60 &
wait $!
FIRMWARE
chmod 755 "$T/home/snake3" "$T/home/bin/snake3"
export SNAKE3_HOME="$T/home" SNAKE3_PIDFILE="$T/pid" SNAKE3_DEFAULTS="$T/defaults"
export SNAKE3_PORT=/dev/null SNAKE3_LOG="$T/log" SNAKE3_TELEMETRY="$T/telemetry.csv"
export SNAKE3_USER=no-such-user-snake3 STOP_WAIT_S=3

# 1. A pid file naming an unrelated process: stop leaves it alone and removes the file.
sleep 300 &
unrelated=$!
others="$others $unrelated"
echo "$unrelated" >"$T/pid"
out=$(sh "$script" stop)
check "stop with a foreign pid says not running" [ "$out" != "${out#*not running}" ]
check "the unrelated process is alive" alive "$unrelated"
check "the foreign pid file is removed" [ ! -e "$T/pid" ]
echo "$unrelated" >"$T/pid"
sh "$script" status >/dev/null
check "status with a foreign pid is 'stopped' (exit 3)" [ $? -eq 3 ]
check "the unrelated process is still alive" alive "$unrelated"

# 2. A stale pid file of a dead process is cleaned.
sh -c 'exit 0' &
dead=$!
wait "$dead"
echo "$dead" >"$T/pid"
out=$(sh "$script" stop)
check "stop with a dead pid succeeds" [ $? -eq 0 ]
check "the stale pid file is removed" [ ! -e "$T/pid" ]
check "it says the pid file was stale" [ "$out" != "${out#*stale pid file}" ]

# 3. Start, start again (refused), stop.
sh "$script" start >"$T/start1" 2>&1
check "start succeeds" [ $? -eq 0 ]
pid=$(cat "$T/pid" 2>/dev/null)
check "the pid file names the running firmware" alive "${pid:-0}"
sh "$script" start >"$T/start2" 2>&1
check "a second start is refused (exit 1)" [ $? -eq 1 ]
check "it says so" grep -q "already running" "$T/start2"
check "the first one still runs" alive "${pid:-0}"
rm -f "$T/pid"
sh "$script" start >"$T/start3" 2>&1
check "a start without the pid file is refused too (exit 1)" [ $? -eq 1 ]
check "naming the running pid" grep -q "pid $pid" "$T/start3"
echo "$pid" >"$T/pid"
sh "$script" stop >/dev/null
check "stop ends the firmware" sh -c "! kill -0 $pid 2>/dev/null"
check "stop removes the pid file" [ ! -e "$T/pid" ]
check "the unrelated process survived it all" alive "$unrelated"

# 4. The user: dropped to when it exists, root only when told to (needs root to test).
if [ "$(id -u)" = 0 ] && id -u nobody >/dev/null 2>&1 && command -v setpriv >/dev/null 2>&1; then
  uid_of() { awk '/^Uid:/ {print $2}' "/proc/$1/status"; }
  SNAKE3_USER=nobody sh "$script" start >/dev/null 2>&1
  pid=$(cat "$T/pid" 2>/dev/null)
  check "with user nobody present the firmware runs as it" [ "$(uid_of "${pid:-0}")" = 65534 ]
  check "the telemetry file is the user's" [ "$(stat -c %u "$T/telemetry.csv")" = 65534 ]
  SNAKE3_USER=nobody sh "$script" stop >/dev/null
  SNAKE3_USER=nobody SNAKE3_AS_ROOT=yes sh "$script" start >/dev/null 2>&1
  pid=$(cat "$T/pid" 2>/dev/null)
  check "SNAKE3_AS_ROOT=yes runs it as root" [ "$(uid_of "${pid:-0}")" = 0 ]
  sh "$script" stop >/dev/null
else
  echo "skipped: the user drop (needs root, user nobody and setpriv)"
fi
exit $fail
