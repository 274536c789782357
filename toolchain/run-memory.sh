#!/usr/bin/env bash
# The memory a `snake3 run` needs, measured: for each run length, the peak resident set of
# `snake3 run --sim --duration D` (GNU time's "Maximum resident set size"), and the largest
# anonymous memory (heap, stacks: what the program itself allocates) and file-backed resident
# memory (the binary and the shared libraries' pages) seen in /proc/PID/smaps_rollup, sampled
# every 50 ms. The anonymous part is what the board's static build needs beside its binary.
#   toolchain/run-memory.sh [BUILD_DIR] [DURATIONS...]
#   toolchain/run-memory.sh build 60 3600
# With MEMORY_TELEMETRY=1 each run also writes its telemetry (to a temporary file).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
shift || true
durations=("$@")
[[ ${#durations[@]} -gt 0 ]] || durations=(60 3600)
snake3="${build}/bin/snake3"
[[ -x "${snake3}" ]] || { echo "run-memory: ${snake3} not built" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "run-memory: /usr/bin/time missing (apt-get install time)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
printf '%-10s %-14s %-16s %-16s %s\n' "duration" "peak RSS MB" "anonymous MB" "file-backed MB" "wall s"
for d in "${durations[@]}"; do
  extra=()
  [[ -n "${MEMORY_TELEMETRY:-}" ]] && extra=(--telemetry "${work}/t.csv")
  start=$(date +%s.%N)
  /usr/bin/time -v -o "${work}/time.txt" "${snake3}" -q run --config configs/fum-snake3.yaml \
    --sim --duration "${d}" "${extra[@]}" >"${work}/out.txt" 2>"${work}/err.txt" &
  tpid=$!
  anon=0
  file=0
  while kill -0 "${tpid}" 2>/dev/null; do
    pid="$(pgrep -P "${tpid}" -x snake3 || true)"
    if [[ -n "${pid}" && -r /proc/${pid}/smaps_rollup ]]; then
      read -r a f < <(awk '/^Anonymous:/ {a=$2} /^Rss:/ {r=$2} END {print a, r - a}' \
        "/proc/${pid}/smaps_rollup" 2>/dev/null || echo "0 0")
      ((a > anon)) && anon=${a}
      ((f > file)) && file=${f}
    fi
    sleep 0.05
  done
  wait "${tpid}" || { echo "run-memory: the ${d} s run failed: $(tail -3 "${work}/err.txt")" >&2; exit 1; }
  end=$(date +%s.%N)
  peak=$(awk -F': ' '/Maximum resident set size/ {print $2}' "${work}/time.txt")
  printf '%-10s %-14.1f %-16.1f %-16.1f %.0f\n' "${d}" "$(echo "${peak}/1024" | bc -l)" \
    "$(echo "${anon}/1024" | bc -l)" "$(echo "${file}/1024" | bc -l)" "$(echo "${end}-${start}" | bc -l)"
done
