#!/usr/bin/env bash
# toolchain/lib/pty-harness.sh's early exits, through the scripts that source it:
#  - a build folder without the binaries is exit 2 naming the missing one;
#  - a script that stops after harness_init but before any dxl-sim started (late-responders.sh
#    with an unknown case) is exit 2 naming it, and its cleanup signals nothing outside the
#    script: no `kill 0`, which would end this test (and whatever shares its process group).
#   test_pty_harness.sh SOURCE_DIR BUILD_DIR
set -u
root="$1"
build="$2"
failures=0
check() {
  local what="$1" rc="$2" want_rc="$3" out="$4" want_text="$5"
  if [[ "${rc}" -ne "${want_rc}" || "${out}" != *"${want_text}"* ]]; then
    echo "FAIL ${what}: exit ${rc} (want ${want_rc}), output: ${out}"
    failures=$((failures + 1))
  else
    echo "ok   ${what}"
  fi
}

out="$("${root}/toolchain/noise-matrix.sh" /nonexistent-build 4 1 2>&1)"
check "a build without binaries" $? 2 "${out}" "noise-matrix: /nonexistent-build/bin/snake3 not built"

if [[ -x "${build}/bin/snake3" && -x "${build}/bin/dxl-sim" ]]; then
  out="$(CASES=bogus "${root}/toolchain/late-responders.sh" "${build}" 1 4 0 2>&1)"
  check "an unknown case before any dxl-sim" $? 2 "${out}" "late-responders: unknown case bogus"
  # Still here: the cleanup did not signal this process group.
  echo "ok   the caller outlived the cleanup"
else
  echo "FAIL ${build}/bin/snake3 or dxl-sim not built"
  failures=$((failures + 1))
fi
exit $((failures > 0))
