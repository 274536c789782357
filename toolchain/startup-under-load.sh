#!/usr/bin/env bash
# Start-up on a loaded host, measured: N fault-free start-ups of the shipped configuration
# against dxl-sim --wire-timing on a pty, each followed by a short gait, while HOGS busy loops
# (one per core by default) keep every core busy at normal priority. Prints one line per run
# (exit code, the start-up's link line) and the count; exits 1 unless every run ended exit 0.
#   toolchain/startup-under-load.sh [BUILD_DIR] [N] [HOGS]
#   toolchain/startup-under-load.sh build 20 2
# dxl-sim runs at normal priority beside the hogs (RT=1: under chrt -f 40, as a servo is not
# paced by the host's scheduler); snake3 asks for SCHED_FIFO itself, as it does on the board.
# The start-up is what this measures (exit 5 is a failed start-up); a run that starts and then
# faults in the gait (exit 3: the loop missed its deadlines on a starved pty) is listed too.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=toolchain/dxl-sim-pty.sh
source toolchain/dxl-sim-pty.sh
build="${1:-build}"
runs="${2:-20}"
hogs="${3:-$(nproc)}"
snake3="${build}/bin/snake3"
dxl_sim="${build}/bin/dxl-sim"
config=configs/fum-snake3.yaml
for b in "${snake3}" "${dxl_sim}"; do
  [[ -x "${b}" ]] || { echo "startup-under-load: ${b} not built" >&2; exit 2; }
done
rt=()
if [[ -n "${RT:-}" ]] && chrt -f 40 true 2>/dev/null; then rt=(chrt -f 40); fi
work="$(mktemp -d)"
hog_pids=()
cleanup() {
  for p in "${hog_pids[@]}"; do kill "${p}" 2>/dev/null || true; done
  kill "${sim_pid:-0}" 2>/dev/null || true
  [[ -n "${KEEP:-}" ]] || rm -rf "${work}"
}
trap cleanup EXIT
for _ in $(seq "${hogs}"); do
  (while :; do :; done) &
  hog_pids+=($!)
done

ok=0
started=0
for run in $(seq "${runs}"); do
  out="${work}/sim-${run}.out"
  start_dxl_sim startup-under-load "${out}" "${work}/sim.err" -- "${rt[@]}" "${dxl_sim}" --ids 1-8 --wire-timing
  log="${work}/run-${run}.log"
  set +e
  "${snake3}" run --config "${config}" --port "${pty}" --duration 5 >"${log}" 2>&1
  rc=$?
  set -e
  kill -INT "${sim_pid}" 2>/dev/null || true
  wait "${sim_pid}" 2>/dev/null || true
  link="$(grep -m1 'link: ' "${log}" | sed 's/^.*link: //' || true)"
  echo "start-up ${run}: exit ${rc}; ${link}"
  grep -q '^outcome' "${log}" && [[ ${rc} -ne 5 ]] && started=$((started + 1))
  if [[ ${rc} -eq 0 ]]; then
    ok=$((ok + 1))
  else
    grep -m2 '^\[E\]\|^fault\|^snake3' "${log}" | sed 's/^/    /' || true
  fi
done
echo "== ${started} of ${runs} start-ups completed, ${ok} of ${runs} runs exit 0, beside ${hogs} busy loop(s)"
[[ ${ok} -eq ${runs} ]]
