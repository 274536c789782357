#!/usr/bin/env bash
# Late responders beside a loaded host, measured: the shipped configuration's start-up and gait
# against dxl-sim --wire-timing on a pty, RUNS times in each of three cases, every run beside
# HOGS busy loops (four by default) at normal priority:
#   drop      1 % of the replies lost                     (dxl-sim --drop 0.01)
#   corrupt   0.15 % of the reply bytes with a bit flipped (dxl-sim --corrupt 0.0015)
#   slow      every reply 3 ms late                        (dxl-sim --delay-us 3000)
# snake3 asks for SCHED_FIFO itself, as on the board; dxl-sim at its own default, SCHED_FIFO 40
# (SIM_RT=N: --rt-priority N; SIM_RT=0 leaves it among the busy loops, where a loaded host
# delays its replies by tens of milliseconds). Prints one line per run (exit code, missed
# deadlines, reads skipped, the link line), then a table; exits 1 unless every run ended exit 0.
#   toolchain/late-responders.sh [BUILD_DIR] [RUNS] [DURATION_S] [HOGS]
#   toolchain/late-responders.sh build 10 10 4      # 30 runs of a 10 s gait: about 6 minutes
#   CASES="slow" toolchain/late-responders.sh ...   # only the cases named
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=toolchain/lib/pty-harness.sh
source toolchain/lib/pty-harness.sh
build="${1:-build}"
runs="${2:-10}"
duration="${3:-20}"
hogs="${4:-4}"
harness_init late-responders "${build}"
sim_rt="${SIM_RT:-40}"
harness_hogs "${hogs}"

t_start=$(date +%s)
failures=0
declare -A finished
for c in ${CASES:-drop corrupt slow}; do
  finished[${c}]=0
  case "${c}" in
    drop) flags=(--drop 0.01) ;;
    corrupt) flags=(--corrupt 0.0015) ;;
    slow) flags=(--delay-us 3000) ;;
    *) echo "late-responders: unknown case ${c} (drop, corrupt, slow)" >&2; exit 2 ;;
  esac
  for run in $(seq "${runs}"); do
    out="${work}/sim-${c}-${run}.out"
    harness_sim late-responders "${out}" -- \
      "${dxl_sim}" --ids 1-8 --wire-timing --seed "${run}" --rt-priority "${sim_rt}" "${flags[@]}"
    log="${work}/run-${c}-${run}.log"
    harness_run "${log}" "${duration}"
    late="$(grep -m1 '^lateness' "${log}" | sed 's/^lateness *//' || echo "no summary")"
    skipped="$(grep -m1 '^reads skipped' "${log}" | sed 's/^reads skipped *//; s/ (not started.*//' || true)"
    echo "${c} ${run}: exit ${rc}; ${late}; skipped ${skipped:-?}"
    link="$(grep -m1 '^link ' "${log}" || true)"
    [[ -n "${link}" ]] && echo "    ${link}"
    if [[ ${rc} -eq 0 ]]; then
      finished[${c}]=$((finished[${c}] + 1))
    else
      failures=$((failures + 1))
      grep -m3 '^fault\|^\[E\]\|^snake3' "${log}" | sed 's/^/    /' || true
    fi
  done
done
echo "== late responders beside ${hogs} busy loops (${duration} s gait, dxl-sim priority" \
  "${sim_rt}), $(($(date +%s) - t_start)) s in all"
for c in ${CASES:-drop corrupt slow}; do echo "${c}: ${finished[${c}]} of ${runs} finished (exit 0)"; done
[[ ${failures} -eq 0 ]]
