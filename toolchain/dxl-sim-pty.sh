# shellcheck shell=bash
# Sourced by the scripts that run against dxl-sim on a pty (the measurement scripts through
# lib/pty-harness.sh, system-test.sh, check-syscalls.sh): starts dxl-sim in the background and
# waits for the pty path it prints first.
#   start_dxl_sim NAME OUT ERR -- COMMAND...   sets sim_pid and pty; exits 2 if no pty came
start_dxl_sim() {
  local name="$1" out="$2" err="$3"
  shift 4
  "$@" >"${out}" 2>"${err}" &
  # shellcheck disable=SC2034 # sim_pid and pty are read by the sourcing script
  sim_pid=$!
  pty=""
  for _ in $(seq 500); do
    pty="$(head -n1 "${out}" 2>/dev/null || true)"
    [[ -n "${pty}" ]] && return 0
    sleep 0.01
  done
  echo "${name}: dxl-sim gave no pty: $(cat "${err}")" >&2
  exit 2
}
