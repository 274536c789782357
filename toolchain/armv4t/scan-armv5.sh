#!/usr/bin/env bash
# Fails when a linked ARM ELF (the static snake3, a test binary) holds any instruction the
# ARM920T cannot run, with the mnemonic list of toolchain/check-armv4t.sh (its --report mode,
# which scans whole linked files: libc, libgcc and libstdc++ code included), or is not tagged
# Tag_CPU_arch v4T. Uses the ARMv4T toolchain's objdump/readelf.
#   toolchain/armv4t/scan-armv5.sh ELF...
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=toolchain/armv4t/env.sh
source "${here}/env.sh"
export SNAKE3_CROSS_PREFIX="${SNAKE3_CROSS_PREFIX:-${SNAKE3_ARMV4T_PREFIX}/bin/${SNAKE3_ARMV4T_TARGET}-}"
(($#)) || { echo "usage: $0 ELF..." >&2; exit 2; }
# libgcc's ARM EHABI unwinder (libgcc/config/arm/libunwind.S) always carries these six VFP
# save/restore routines. The unwinder calls them only for an unwind entry that says VFP
# registers were saved (EHABI opcodes 0xb3, 0xc8, 0xc9, 0xd0-0xd7), which no soft-float code
# (-mfloat-abi=soft: no VFP register is ever used) has: they are linked, never executed. Only
# these names are allowed, each reported; any other hit fails.
readonly UNREACHABLE_VFP='^  __gnu_Unwind_(Save|Restore)_VFP(_D|_D_16_to_31)? '
failed=0
for f in "$@"; do
  # --report ends in `head -60` under pipefail: a long list exits 141 (SIGPIPE) with its first
  # 60 lines printed, so its status is not used; a file it could not read has no v4T tag below.
  out="$("${here}/../check-armv4t.sh" --report "$f" || true)"
  tag="$(sed -n '1s/.*(Tag_CPU_arch \(.*\))$/\1/p' <<<"$out")"
  hits="$(grep '^  ' <<<"$out" | grep -cEv "${UNREACHABLE_VFP}" || true)"
  allowed="$(grep -cE "${UNREACHABLE_VFP}" <<<"$out" || true)"
  insns="$("${SNAKE3_CROSS_PREFIX}objdump" -d --no-show-raw-insn "$f" | grep -c $'^ *[0-9a-f]\+:\t' || true)"
  if [[ "$hits" != 0 || "$tag" != v4T ]]; then
    echo "scan-armv5: FAIL $f: Tag_CPU_arch ${tag:-none}, ARMv5+/VFP code in ${hits} functions (the list stops at 60):"
    sed -n '2,$p' <<<"$out" | grep -Ev "${UNREACHABLE_VFP}" || true
    failed=1
  else
    note=""
    ((allowed == 0)) || note=" (but ${allowed} unreachable VFP routines of libgcc's EHABI unwinder)"
    echo "scan-armv5: $f: ${insns} instructions, none ARMv5+/VFP${note}, Tag_CPU_arch v4T"
  fi
done
exit "$failed"
