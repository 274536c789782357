#!/usr/bin/env bash
# Start-up on a loaded host, measured: N fault-free start-ups of the shipped configuration
# against dxl-sim --wire-timing on a pty, each followed by a short gait, while HOGS busy loops
# (one per core by default) keep every core busy at normal priority. Prints one line per run
# (exit code, the start-up's link line) and the count; exits 1 unless every run ended exit 0.
#   toolchain/startup-under-load.sh [BUILD_DIR] [N] [HOGS]
#   toolchain/startup-under-load.sh build 20 2
# dxl-sim runs at normal priority beside the hogs (RT=1: at SCHED_FIFO 40, as a servo is not
# paced by the host's scheduler); snake3 asks for SCHED_FIFO itself, as it does on the board.
# The start-up is what this measures (exit 5 is a failed start-up); a run that starts and then
# faults in the gait (exit 3: the loop missed its deadlines on a starved pty) is listed too.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=toolchain/lib/pty-harness.sh
source toolchain/lib/pty-harness.sh
build="${1:-build}"
runs="${2:-20}"
hogs="${3:-$(nproc)}"
harness_init startup-under-load "${build}"
# dxl-sim asks for SCHED_FIFO by itself unless told --rt-priority 0.
sim_rt=0
if [[ -n "${RT:-}" ]]; then sim_rt=40; fi
harness_hogs "${hogs}"

ok=0
started=0
for run in $(seq "${runs}"); do
  out="${work}/sim-${run}.out"
  harness_sim startup-under-load "${out}" -- "${dxl_sim}" --ids 1-8 --wire-timing --rt-priority "${sim_rt}"
  log="${work}/run-${run}.log"
  harness_run "${log}" 5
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
