#!/usr/bin/env bash
# Noise ride-through, measured: for each seed, the shipped configuration's start-up and gait
# against dxl-sim --wire-timing on a pty with 1 % of the replies dropped, then with 1 % of the
# replies corrupted. Prints one line per run (seed, fault, exit code, the summary's packets
# line) and a table; exits 1 if any run did not end with exit 0.
#   toolchain/noise-matrix.sh [BUILD_DIR] [DURATION_S] [SEEDS]
#   toolchain/noise-matrix.sh build 60 "1 2 3 4 5 6 7 8 9 10"
# Run it on a quiet machine: both programs ask for SCHED_FIFO (snake3 for its loop, dxl-sim at
# priority 40 unless told --rt-priority 0), but a pty is still paced by the host's scheduler.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=toolchain/lib/pty-harness.sh
source toolchain/lib/pty-harness.sh
build="${1:-build}"
duration="${2:-60}"
seeds="${3:-1 2 3 4 5 6 7 8 9 10}"
harness_init noise-matrix "${build}"

failures=0
table=""
for seed in ${seeds}; do
  row="seed ${seed}:"
  for fault in drop corrupt; do
    out="${work}/sim-${seed}-${fault}.out"
    # --drop 0.01: 1 % of the replies lost; --corrupt-replies 0.01: 1 % of the replies with a bit
    # flipped (dxl-sim's --corrupt is per byte: 0.01 would garble about 11 % of the replies).
    flag="--drop"
    [[ "${fault}" == corrupt ]] && flag="--corrupt-replies"
    harness_sim noise-matrix "${out}" -- \
      "${dxl_sim}" --ids 1-8 --wire-timing --seed "${seed}" "${flag}" 0.01
    log="${work}/run-${seed}-${fault}.log"
    harness_run "${log}" "${duration}"
    packets="$(grep -m1 '^packets' "${log}" || echo "no summary")"
    link="$(grep -m1 '^link ' "${log}" || true)"
    echo "seed ${seed} ${fault} 1%: exit ${rc}; ${packets}"
    [[ -n "${link}" ]] && echo "    ${link}"
    if [[ ${rc} -ne 0 ]]; then
      failures=$((failures + 1))
      grep -m3 -i 'fault\|error' "${log}" | sed 's/^/    /' || true
    fi
    row="${row} ${fault}=${rc}"
  done
  table="${table}${row}"$'\n'
done
echo "== noise matrix (${duration} s gait, exit codes)"
printf '%s' "${table}"
echo "${failures} run(s) not exit 0"
[[ ${failures} -eq 0 ]]
