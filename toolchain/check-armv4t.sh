#!/usr/bin/env bash
# Fails when our own object files hold an instruction the ARM920T (ARMv4T, no FPU) cannot run:
# clz, blx, ldrd/strd, pld, the ARMv5TE DSP multiplies and saturating adds, ARMv6+ forms, and
# any VFP/FPA/coprocessor-10/11 instruction; or when an object is not tagged Tag_CPU_arch v4T.
# Built with an ARMv4T toolchain, objects that pass make a firmware fit for the ARM920T.
#
#   toolchain/check-armv4t.sh [BUILD_DIR]        default build-cross; scans BUILD_DIR/**/*.o
#   toolchain/check-armv4t.sh --report ELF...    lists (does not fail on) v5+ code in linked
#                                                files, by function: shows what Debian's
#                                                ARMv5TE libgcc/libstdc++ bring in
#   toolchain/check-armv4t.sh --self-test        proves the check catches ARMv5 and VFP code
#
# SNAKE3_CROSS_PREFIX picks the binutils (default arm-linux-gnueabi-).
set -euo pipefail
prefix="${SNAKE3_CROSS_PREFIX:-arm-linux-gnueabi-}"
objdump="${prefix}objdump"
readelf="${prefix}readelf"

# The mnemonic is the third tab-separated field of `objdump -d` (address, encoding, mnemonic).
# Condition codes may follow the base (clzeq) and, in old syntax, sit inside it (ldreqd).
cond='(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?'
bad="^(clz${cond}|blx${cond}|(ldr|str)${cond}d|(ldr|str)d${cond}|pld|pli"
bad+="|smul(bb|bt|tb|tt|wb|wt)${cond}|smla(bb|bt|tb|tt|wb|wt)${cond}|smlal(bb|bt|tb|tt)${cond}"
bad+="|q(d)?(add|sub)${cond}|mcrr${cond}|mrrc${cond}|bkpt"
bad+="|ldrex.*|strex.*|clrex|rev.*|[su]xt.*|sel|dmb|dsb|isb|movw|movt|ubfx|sbfx|bfi|bfc|rbit"
bad+="|v[a-z0-9.]*|f(ld|st|add|sub|mul|div|cpy|abs|neg|sqrt|cmp|mrx|mxr|mstat|mdrr|mrrd|mdhr|mdlr|mrdh|mrdl|sito|uito|tosi|toui)[a-z0-9]*"
bad+="|(ldc|stc|cdp|mcr|mrc)2?${cond}l?[[:space:]]+p1[01]).*"

scan() {  # scan FILE -> offending lines "function: mnemonic operands", empty when clean
  "$objdump" -d --no-show-raw-insn "$1" | awk -v bad="$bad" '
    /^[0-9a-f]+ <.*>:$/ { fn = $2; gsub(/^<|>:$/, "", fn); next }
    /^ *[0-9a-f]+:\t/ {
      n = split($0, f, "\t")
      if (n >= 2) {
        insn = f[2]; for (i = 3; i <= n; i++) insn = insn "\t" f[i]
        if (insn ~ /^\.(word|short|byte)/) next
        if (insn ~ bad) print fn ": " insn
      }
    }'
}

arch_tag() { "$readelf" -A "$1" 2>/dev/null | awk -F': ' '/Tag_CPU_arch:/ { print $2; exit }'; }

check_objects() {
  local dir="$1" n=0 failed=0 tag hits
  [ -d "$dir" ] || { echo "check-armv4t: no build dir $dir" >&2; return 2; }
  while IFS= read -r -d '' o; do
    n=$((n + 1))
    tag="$(arch_tag "$o")"
    hits="$(scan "$o")"
    if [ -n "$hits" ] || { [ -n "$tag" ] && [ "$tag" != "v4T" ]; }; then
      failed=$((failed + 1))
      echo "check-armv4t: ${o#"$dir"/} (Tag_CPU_arch ${tag:-none})" >&2
      [ -z "$hits" ] || sed 's/^/  /' <<<"$hits" | head -20 >&2
    fi
    # CMake's own probes (compiler id, try_compile) live in <build>/CMakeFiles: not our code.
  done < <(find "$dir" -path "$dir/CMakeFiles" -prune -o -name '*.o' -type f -print0)
  if [ "$n" -eq 0 ]; then
    echo "check-armv4t: no object files under $dir" >&2
    return 2
  fi
  if [ "$failed" -ne 0 ]; then
    echo "check-armv4t: FAIL: $failed of $n objects hold code the ARM920T cannot run" >&2
    return 1
  fi
  echo "check-armv4t: $n objects, no ARMv5+/VFP instruction, all Tag_CPU_arch v4T"
}

report() {
  local f
  for f in "$@"; do
    echo "== $f (Tag_CPU_arch $(arch_tag "$f"))"
    scan "$f" | awk -F': ' '{ split($2, m, /[ \t]/); c[$1 " " m[1]]++ }
      END { for (k in c) print "  " k " x" c[k] }' | sort | head -60
  done
}

self_test() {
  local t
  t="$(mktemp -d)"
  trap 'rm -rf "$t"' RETURN
  mkdir -p "$t/good" "$t/v5" "$t/vfp"
  printf 'unsigned f(unsigned x) { return __builtin_clz(x) + x / 3u; }\n' >"$t/a.c"
  printf 'double g(double a, double b) { return a * b + 1.0; }\n' >"$t/b.c"
  "${prefix}gcc" -O2 -march=armv4t -mtune=arm920t -marm -c "$t/a.c" -o "$t/good/a.o"
  "${prefix}gcc" -O2 -march=armv4t -mtune=arm920t -marm -c "$t/b.c" -o "$t/good/b.o"
  "${prefix}gcc" -O2 -march=armv5te -marm -c "$t/a.c" -o "$t/v5/a.o"
  "${prefix}gcc" -O2 -march=armv5te -marm -mfpu=vfp -mfloat-abi=softfp -c "$t/b.c" -o "$t/vfp/b.o"
  check_objects "$t/good" >/dev/null || { echo "self-test: armv4t objects rejected" >&2; return 1; }
  if check_objects "$t/v5" 2>/dev/null; then echo "self-test: clz not caught" >&2; return 1; fi
  if check_objects "$t/vfp" 2>/dev/null; then echo "self-test: VFP not caught" >&2; return 1; fi
  echo "check-armv4t: self-test passed (armv4t accepted; armv5te clz and VFP rejected)"
}

case "${1:-}" in
  --self-test) self_test ;;
  --report) shift; report "$@" ;;
  *) check_objects "${1:-build-cross}" ;;
esac
