#!/usr/bin/env bash
# The ARMv4T proof, on a machine where build-toolchain.sh has finished:
#   1. the dependencies into the toolchain's sysroot (build-deps.sh; stamped, so fast again),
#   2. a static build of snake3, dxl-sim and the tests with the cross-armv4t preset,
#   3. the unit tests under qemu-arm -cpu ti925t (ctest --preset cross-armv4t),
#   4. a scan of the linked snake3 and dxl-sim for ARMv5+/VFP instructions (none allowed),
#   5. the gait: the static snake3 runs `run --port` against the static dxl-sim's pty, both
#      under the ARMv4T CPU model, and must end with exit code 0.
# Prints the figures (sizes, test counts, times).
#   toolchain/armv4t/test-ti925t.sh [extra ctest args]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "${here}/../.." && pwd)"
# shellcheck source=toolchain/armv4t/env.sh
source "${here}/env.sh"
if [[ ! -f "${SNAKE3_ARMV4T_STAMP}" ]]; then
  echo "test-ti925t: no complete ARMv4T toolchain in ${SNAKE3_ARMV4T_DIR} (build-toolchain.sh)" >&2
  exit 1
fi
NICE=(nice -n 19 ionice -c3)
JOBS="${JOBS:-2}"
cd "${root}"
t0=$(date +%s)
echo "== ARMv4T dependencies"
"${here}/build-deps.sh"
echo "== configure + build (static, cross-armv4t)"
cmake --preset cross-armv4t
"${NICE[@]}" cmake --build --preset cross-armv4t -j "${JOBS}"
bin="${root}/build-armv4t/bin"
echo "== unit tests under qemu-arm -cpu ti925t"
export QEMU_CPU=ti925t
ctest --preset cross-armv4t -j "${JOBS}" "$@"
echo "== ARMv5 scan of the linked binaries"
"${here}/scan-armv5.sh" "${bin}/snake3" "${bin}/dxl-sim"
file "${bin}/snake3"
strip_dir="$(mktemp -d)"
trap 'rm -rf "${strip_dir}"; [[ -z "${sim_pid:-}" ]] || kill "${sim_pid}" 2>/dev/null || true' EXIT
"${SNAKE3_ARMV4T_PREFIX}/bin/${SNAKE3_ARMV4T_TARGET}-strip" -o "${strip_dir}/snake3" "${bin}/snake3"
echo "snake3 static: $(stat -c %s "${bin}/snake3") bytes, stripped $(stat -c %s "${strip_dir}/snake3") bytes"

echo "== gait: static snake3 against static dxl-sim, both on qemu's ARMv4T model"
sim_out="${strip_dir}/dxl-sim.out"
qemu-arm -cpu ti925t "${bin}/dxl-sim" --ids 1-8 >"${sim_out}" 2>"${strip_dir}/dxl-sim.err" &
sim_pid=$!
for _ in $(seq 100); do
  [[ -s "${sim_out}" ]] && break
  sleep 0.1
done
pty="$(head -n 1 "${sim_out}")"
[[ -e "${pty}" ]] || { echo "dxl-sim gave no pty"; cat "${strip_dir}/dxl-sim.err"; exit 1; }
echo "dxl-sim on ${pty}"
# Both sides are emulated (on a shared 2-core machine): the timing is qemu's, not the board's.
# So the loop runs at 25 Hz, a reply may take 50 ms, and late ticks (and a tick starting up to
# 10 s after its slot: loop.max_stall_s) are counted, not a fault;
# what is tested is that the ARMv4T binary finds the chain and runs the gait to its end.
qemu-arm -cpu ti925t "${bin}/snake3" run --config configs/fum-snake3.yaml --port "${pty}" \
  --duration 5 --rate 25 --no-rt --set bus.reply_margin_us=50000 \
  --set loop.missed_deadline_budget=1000000 --set loop.max_stall_s=10 \
  --telemetry "${strip_dir}/telemetry.csv"
echo "gait: exit 0, $(($(wc -l <"${strip_dir}/telemetry.csv") - 1)) telemetry rows"
kill "${sim_pid}"
wait "${sim_pid}" || true
sim_pid=""
echo "== ARMv4T suite passed in $(($(date +%s) - t0)) s"
