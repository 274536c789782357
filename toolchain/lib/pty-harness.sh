# shellcheck shell=bash
# Sourced, from the repository's root, by the measurement scripts that run the shipped
# configuration against dxl-sim on a pty (late-responders.sh, noise-matrix.sh,
# startup-under-load.sh): the binaries, a work folder, busy loops beside the runs, one run.
#   harness_init NAME BUILD_DIR  sets snake3, dxl_sim and config (exit 2 naming a binary that is
#                                not built) and work, a temporary folder removed at exit unless
#                                KEEP is set; at exit the busy loops and dxl-sim are stopped
#   harness_hogs N               N busy loops at normal priority, until exit
#   harness_sim NAME OUT -- COMMAND...
#                                dxl-sim in the background (start_dxl_sim, its stderr in
#                                ${work}/sim.err): sets sim_pid and pty
#   harness_run LOG DURATION_S   `snake3 run` of the configuration on ${pty} for DURATION_S,
#                                stdout and stderr in LOG; sets rc to its exit code, then stops
#                                dxl-sim (SIGINT, waited for)
# shellcheck source=toolchain/dxl-sim-pty.sh
source "$(dirname "${BASH_SOURCE[0]}")/../dxl-sim-pty.sh"

hog_pids=()

harness_cleanup() {
  for p in "${hog_pids[@]}"; do kill "${p}" 2>/dev/null || true; done
  # Only a dxl-sim that was started: `kill 0` would signal this whole process group.
  if [[ -n "${sim_pid:-}" ]]; then kill "${sim_pid}" 2>/dev/null || true; fi
  [[ -n "${KEEP:-}" ]] || rm -rf "${work}"
}

harness_init() {
  local name="$1" build="$2"
  snake3="${build}/bin/snake3"
  dxl_sim="${build}/bin/dxl-sim"
  # shellcheck disable=SC2034 # read by the sourcing script
  config=configs/fum-snake3.yaml
  for b in "${snake3}" "${dxl_sim}"; do
    [[ -x "${b}" ]] || { echo "${name}: ${b} not built" >&2; exit 2; }
  done
  work="$(mktemp -d)"
  trap harness_cleanup EXIT
}

harness_hogs() {
  for _ in $(seq "$1"); do
    (while :; do :; done) &
    hog_pids+=($!)
  done
}

harness_sim() {
  local name="$1" out="$2"
  shift 3
  start_dxl_sim "${name}" "${out}" "${work}/sim.err" -- "$@"
}

harness_run() {
  local log="$1" duration="$2"
  set +e
  "${snake3}" run --config "${config}" --port "${pty}" --duration "${duration}" >"${log}" 2>&1
  # shellcheck disable=SC2034 # read by the sourcing script
  rc=$?
  set -e
  kill -INT "${sim_pid}" 2>/dev/null || true
  wait "${sim_pid}" 2>/dev/null || true
}
