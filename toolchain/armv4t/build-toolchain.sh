#!/usr/bin/env bash
# Build an arm-linux-uclibcgnueabi cross toolchain for the Mini2440's ARM920T (ARMv4T, no FPU:
# --with-arch=armv4t --with-float=soft) only from sources that Debian 12 ships as binary
# packages: binutils-source 2.40, gcc-12-source 12.2.0, uclibc-source (uClibc-ng 1.0.35) and the
# Linux 6.1 UAPI headers of linux-libc-dev-armel-cross. Nothing is fetched from anywhere else.
#
# Why uClibc-ng and not glibc: Debian 12's glibc 2.36 needs Linux >= 3.2, while Mini2440 boards
# run vendor 2.6.x/3.x kernels (mainline dropped S3C24xx in 6.3); uClibc-ng runs on 2.6 kernels
# and has ARMv4T code paths (BX returns, atomics through the kernel helper at 0xffff0fc0).
#
# Resumable: each stage leaves a stamp in $SNAKE3_ARMV4T_DIR/build/stamps/<stage>.done holding
# its duration, and a re-run continues at the first stage without a stamp; inside a stage that
# was cut off, a configured build tree (its .configured marker) is kept and make resumes in it. Each stage logs to
# $SNAKE3_ARMV4T_DIR/logs/<stage>.log. Every heavy step runs under nice -n 19 / ionice -c3
# with make -j$JOBS (default 2): the build machines are shared.
#
# Usage: toolchain/armv4t/build-toolchain.sh [--status] [--force STAGE]
#   --status       print the stages, their stamps and durations, then exit
#   --force STAGE  delete STAGE's stamp and every later one, then build
set -euo pipefail

readonly STAGES=(sources headers binutils gcc1 uclibc gcc2 gcc2libs specs verify)

here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=toolchain/armv4t/env.sh
source "${here}/env.sh"

JOBS="${JOBS:-2}"
BUILD="${SNAKE3_ARMV4T_DIR}/build"
SRC="${BUILD}/src"
STAMPS="${BUILD}/stamps"
LOGS="${SNAKE3_ARMV4T_DIR}/logs"
NICE=(nice -n 19 ionice -c3)
# The compiler itself at -O0 (5-8x faster to build on 2 cores); the code it generates and the
# target libraries (libgcc, uClibc-ng, libstdc++) are still optimised, see *_FOR_TARGET.
HOST_FLAGS="-O0 -pipe"
TARGET_FLAGS="-O2 -pipe"

ARCH_FLAGS=(--with-arch=armv4t --with-tune=arm920t --with-float=soft --with-mode=arm
  --with-abi=aapcs-linux)

mkdir -p "${SRC}" "${STAMPS}" "${LOGS}"

status() {
  local s total=0
  for s in "${STAGES[@]}"; do
    if [[ -f "${STAMPS}/${s}.done" ]]; then
      local t
      t="$(cat "${STAMPS}/${s}.done")"
      total=$((total + t))
      printf '  %-9s done  %5d s\n' "${s}" "${t}"
    else
      printf '  %-9s -\n' "${s}"
    fi
  done
  printf '  total     %5d s (%d min)\n' "${total}" $((total / 60))
}

if [[ "${1:-}" == "--status" ]]; then
  echo "ARMv4T toolchain in ${SNAKE3_ARMV4T_PREFIX}"
  status
  exit 0
fi
if [[ "${1:-}" == "--force" ]]; then
  found=0
  for s in "${STAGES[@]}"; do
    [[ "${s}" == "${2:?--force needs a stage}" ]] && found=1
    ((found)) && rm -f "${STAMPS}/${s}.done"
  done
  ((found)) || { echo "unknown stage $2 (stages: ${STAGES[*]})" >&2; exit 2; }
fi

# One build at a time per cache dir (a second session would otherwise race the first).
exec 9>"${BUILD}/.lock"
if ! flock -n 9; then
  echo "another build-toolchain.sh holds ${BUILD}/.lock; see ${LOGS}/ (or --status)" >&2
  exit 1
fi

# Debian's ARMv5TE cross tools (arm-linux-gnueabi-*) must not be picked up by any configure
# step (blocker 4): our triple differs, and our own bin/ goes first on PATH.
export PATH="${SNAKE3_ARMV4T_PREFIX}/bin:/usr/sbin:/usr/bin:/sbin:/bin"
unset CC CXX CFLAGS CXXFLAGS LDFLAGS CPPFLAGS

stage_sources() {
  local pkgs=(binutils-source gcc-12-source uclibc-source libgmp-dev libmpfr-dev libmpc-dev
    flex bison texinfo gawk bc file rsync xz-utils qemu-user)
  local missing=()
  local p
  for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "${p}" 2>/dev/null | grep -q 'install ok installed' ||
      missing+=("${p}")
  done
  if ((${#missing[@]})); then
    echo "apt-get install ${missing[*]}"
    apt-get -o DPkg::Lock::Timeout=600 install -y --no-install-recommends "${missing[@]}"
  fi
  rm -rf "${SRC:?}"/*
  echo "unpacking binutils, gcc, uClibc-ng"
  "${NICE[@]}" tar -C "${SRC}" -xf /usr/src/binutils/binutils-2.40.tar.xz
  "${NICE[@]}" tar -C "${SRC}" -xf /usr/src/gcc-12/gcc-12.2.0-dfsg.tar.xz
  "${NICE[@]}" tar -C "${SRC}" -xf /usr/src/uClibc-ng-1.0.35.tar.xz
  ls "${SRC}"
}

stage_headers() {
  # The Linux 6.1 UAPI headers for ARM, from Debian's linux-libc-dev-armel-cross (arch: all),
  # downloaded as a .deb and unpacked: only the kernel's directories go into the sysroot,
  # not the glibc headers that sit beside them in /usr/arm-linux-gnueabi/include.
  local d="${BUILD}/kheaders"
  rm -rf "${d}"
  mkdir -p "${d}"
  (cd "${d}" && apt-get download linux-libc-dev-armel-cross)
  dpkg-deb -x "${d}"/linux-libc-dev-armel-cross_*.deb "${d}/x"
  mkdir -p "${SNAKE3_ARMV4T_SYSROOT}/usr/include"
  cp -a "${d}/x/usr/arm-linux-gnueabi/include/." "${SNAKE3_ARMV4T_SYSROOT}/usr/include/"
  ls "${SNAKE3_ARMV4T_SYSROOT}/usr/include"
  grep LINUX_VERSION_CODE "${SNAKE3_ARMV4T_SYSROOT}/usr/include/linux/version.h"
}

stage_binutils() {
  local b="${BUILD}/binutils"
  if fresh_tree "${b}"; then
    CFLAGS="${HOST_FLAGS}" CXXFLAGS="${HOST_FLAGS}" "${NICE[@]}" "${SRC}/binutils-2.40/configure" \
      --target="${SNAKE3_ARMV4T_TARGET}" --prefix="${SNAKE3_ARMV4T_PREFIX}" \
      --with-sysroot="${SNAKE3_ARMV4T_SYSROOT}" --disable-nls --disable-werror \
      --disable-multilib --disable-gdb --disable-gdbserver --disable-gprofng --disable-sim
    touch .configured
  fi
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true
  "${NICE[@]}" make install MAKEINFO=true
}

# fresh_tree DIR: DIR is kept when an earlier run configured it (make then resumes there);
# otherwise it is made empty. Returns 0 when DIR must be configured.
fresh_tree() {
  if [[ -f "$1/.configured" ]]; then
    echo "resuming in the configured tree $1"
    cd "$1"
    return 1
  fi
  rm -rf "$1"
  mkdir -p "$1"
  cd "$1"
}

# Blocker 1: the dfsg tarball's tm.texi.in lost its @hook lines, so genhooks fails at install
# ("No place specified to document hook"); the docs are not needed: mark them built.
gcc_skip_texi() { touch "$1/gcc/s-tm-texi"; }

stage_gcc1() {
  # A C-only compiler without a C library, enough to build libgcc and uClibc-ng.
  local b="${BUILD}/gcc1"
  if fresh_tree "${b}"; then
    CFLAGS="${HOST_FLAGS}" CXXFLAGS="${HOST_FLAGS}" \
      CFLAGS_FOR_TARGET="${TARGET_FLAGS}" CXXFLAGS_FOR_TARGET="${TARGET_FLAGS}" \
      "${NICE[@]}" "${SRC}/gcc-12.2.0/configure" \
      --target="${SNAKE3_ARMV4T_TARGET}" --prefix="${SNAKE3_ARMV4T_PREFIX}" \
      --with-sysroot="${SNAKE3_ARMV4T_SYSROOT}" "${ARCH_FLAGS[@]}" \
      --disable-multilib --without-headers --with-newlib --disable-shared --disable-threads \
      --enable-languages=c --disable-nls --disable-libssp --disable-libquadmath \
      --disable-libgomp --disable-libatomic --disable-libsanitizer --disable-decimal-float \
      --disable-lto --disable-bootstrap --disable-werror
    touch .configured
  fi
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true all-gcc
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true all-target-libgcc
  gcc_skip_texi "${b}"
  "${NICE[@]}" make MAKEINFO=true install-gcc install-target-libgcc
}

# Set KEY in a uClibc-ng .config: "y", "n" (not set) or a quoted string value.
ucfg() {
  local key="$1" val="$2" f=.config
  sed -i -e "/^${key}=/d" -e "/^# ${key} is not set/d" "${f}"
  if [[ "${val}" == n ]]; then
    echo "# ${key} is not set" >>"${f}"
  else
    echo "${key}=${val}" >>"${f}"
  fi
}

stage_uclibc() {
  local b="${BUILD}/uclibc"
  if [[ -f "${b}/.configured" ]]; then
    cd "${b}"
    uclibc_make
    return
  fi
  rm -rf "${b}"
  cp -a "${SRC}/uClibc-ng-1.0.35" "${b}"
  cd "${b}"
  make ARCH=arm defconfig >/dev/null
  # Little-endian EABI, soft float, NPTL + TLS (std::thread), wide chars for libstdc++'s
  # wchar_t parts, no locales (blocker 3: libstdc++ uses --enable-clocale=generic), C99 math.
  ucfg ARCH_WANTS_BIG_ENDIAN n
  ucfg ARCH_BIG_ENDIAN n
  ucfg ARCH_WANTS_LITTLE_ENDIAN y
  ucfg ARCH_LITTLE_ENDIAN y
  ucfg CONFIG_ARM_EABI y
  ucfg UCLIBC_HAS_FPU n
  ucfg UCLIBC_HAS_SOFT_FLOAT y
  ucfg DO_C99_MATH y
  ucfg DO_XSI_MATH y
  ucfg UCLIBC_HAS_LONG_DOUBLE_MATH y
  ucfg HAS_NO_THREADS n
  ucfg UCLIBC_HAS_LINUXTHREADS n
  ucfg UCLIBC_HAS_THREADS_NATIVE y
  ucfg UCLIBC_HAS_THREADS y
  ucfg UCLIBC_HAS_TLS y
  ucfg UCLIBC_HAS_STDIO_FUTEXES y
  ucfg UCLIBC_HAS_WCHAR y
  ucfg UCLIBC_HAS_LOCALE n
  ucfg UCLIBC_HAS_IPV6 y
  ucfg UCLIBC_HAS_RESOLVER_SUPPORT y
  ucfg UCLIBC_SUSV2_LEGACY y
  ucfg UCLIBC_SUSV3_LEGACY y
  ucfg UCLIBC_SUSV4_LEGACY y
  ucfg UCLIBC_HAS_PROGRAM_INVOCATION_NAME y
  ucfg UCLIBC_HAS_GETPT y
  ucfg UCLIBC_HAS_LIBUTIL y
  ucfg UCLIBC_HAS_UTMPX y
  ucfg UCLIBC_HAS_UTMP y
  ucfg UCLIBC_HAS_NFTW y
  ucfg UCLIBC_HAS_FTW y
  ucfg UCLIBC_HAS_WORDEXP y
  ucfg UCLIBC_HAS_CONTEXT_FUNCS y
  ucfg UCLIBC_HAS_PRINTF_M_SPEC y
  ucfg UCLIBC_HAS_SSP y
  ucfg UCLIBC_HAS_BACKTRACE n
  # getifaddrs() and <ifaddrs.h> (cpp-httplib, the operator console, needs them): netlink.
  ucfg UCLIBC_USE_NETLINK y
  ucfg UCLIBC_SUPPORT_AI_ADDRCONFIG y
  ucfg KERNEL_HEADERS "\"${SNAKE3_ARMV4T_SYSROOT}/usr/include\""
  ucfg RUNTIME_PREFIX '"/"'
  ucfg DEVEL_PREFIX '"/usr/"'
  ucfg CROSS_COMPILER_PREFIX "\"${SNAKE3_ARMV4T_TARGET}-\""
  ucfg UCLIBC_EXTRA_CFLAGS "\"-march=armv4t -mtune=arm920t -marm -mfloat-abi=soft\""
  ucfg DOSTRIP n
  make ARCH=arm olddefconfig >/dev/null
  # Fail here, not at run time, if Kconfig dropped one of the choices that matter.
  local want
  for want in CONFIG_ARM_EABI=y ARCH_WANTS_LITTLE_ENDIAN=y UCLIBC_HAS_THREADS_NATIVE=y \
    UCLIBC_HAS_TLS=y UCLIBC_HAS_WCHAR=y DO_C99_MATH=y UCLIBC_HAS_SOFT_FLOAT=y; do
    grep -qx "${want}" .config || { echo "uClibc-ng .config lacks ${want}" >&2; return 1; }
  done
  cp .config "${LOGS}/uclibc.config"
  touch .configured
  uclibc_make
}

uclibc_make() {
  "${NICE[@]}" make -j"${JOBS}" ARCH=arm CROSS_COMPILE="${SNAKE3_ARMV4T_TARGET}-" \
    PREFIX="${SNAKE3_ARMV4T_SYSROOT}" all
  "${NICE[@]}" make ARCH=arm CROSS_COMPILE="${SNAKE3_ARMV4T_TARGET}-" \
    PREFIX="${SNAKE3_ARMV4T_SYSROOT}" install
}

stage_gcc2() {
  # The final C/C++ compiler against uClibc-ng (the compiler only; its libraries: gcc2libs).
  # No locales in uClibc-ng: the generic C locale model (blocker 3).
  local b="${BUILD}/gcc2"
  if fresh_tree "${b}"; then
    CFLAGS="${HOST_FLAGS}" CXXFLAGS="${HOST_FLAGS}" \
      CFLAGS_FOR_TARGET="${TARGET_FLAGS}" CXXFLAGS_FOR_TARGET="${TARGET_FLAGS}" \
      "${NICE[@]}" "${SRC}/gcc-12.2.0/configure" \
      --target="${SNAKE3_ARMV4T_TARGET}" --prefix="${SNAKE3_ARMV4T_PREFIX}" \
      --with-sysroot="${SNAKE3_ARMV4T_SYSROOT}" "${ARCH_FLAGS[@]}" \
      --disable-multilib --enable-languages=c,c++ --enable-shared --enable-threads=posix \
      --enable-tls --enable-__cxa_atexit --enable-clocale=generic --disable-libsanitizer \
      --disable-libquadmath --disable-libgomp --disable-libssp --disable-nls --disable-lto \
      --disable-bootstrap --disable-werror
    touch .configured
  fi
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true all-gcc
}

stage_gcc2libs() {
  # libgcc (shared and static), libstdc++ and libatomic for ARMv4T, then the installation.
  cd "${BUILD}/gcc2"
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true all-target-libgcc
  "${NICE[@]}" make -j"${JOBS}" MAKEINFO=true all-target-libstdc++-v3 all-target-libatomic
  gcc_skip_texi "${BUILD}/gcc2"
  "${NICE[@]}" make MAKEINFO=true install-gcc install-target-libgcc \
    install-target-libstdc++-v3 install-target-libatomic
}

stage_specs() {
  # uClibc-ng >= 1.0.32 has libpthread merged into libc (libpthread.a is an empty archive), but
  # libstdc++'s gthr-posix.h still calls pthread_* through weak references, as for an old glibc.
  # In a static link a weak reference pulls no archive member: std::thread::join() is linked
  # with its pthread_join call turned into a nop and "fails" with the thread handle as its error
  # code (measured: "terminate called ... std::system_error: Unknown error 1073734480"). So the
  # driver's specs make every static link require the pthread functions libstdc++ uses; the
  # members come from libc.a, the cost is a few KiB. Installed as the compiler's own `specs`
  # file, read before the built-in specs, so no project needs a flag for it.
  local gcc="${SNAKE3_ARMV4T_PREFIX}/bin/${SNAKE3_ARMV4T_TARGET}-gcc"
  local libc="${SNAKE3_ARMV4T_SYSROOT}/usr/lib/libc.a"
  local dir s defined syms=()
  dir="$(dirname "$("${gcc}" -print-libgcc-file-name)")"
  rm -f "${dir}/specs"
  # Read once (a `nm | grep -q` pipe fails under pipefail when grep stops early).
  defined="$("${SNAKE3_ARMV4T_TARGET}-nm" "${libc}" 2>/dev/null | awk '$2 == "T" || $2 == "W" { print $3 }')"
  for s in pthread_once pthread_getspecific pthread_setspecific pthread_create pthread_join \
    pthread_equal pthread_self pthread_detach pthread_cancel sched_yield pthread_mutex_lock \
    pthread_mutex_trylock pthread_mutex_timedlock pthread_mutex_unlock pthread_mutex_init \
    pthread_mutex_destroy pthread_cond_init pthread_cond_broadcast pthread_cond_signal \
    pthread_cond_wait pthread_cond_timedwait pthread_cond_destroy pthread_key_create \
    pthread_key_delete pthread_mutexattr_init pthread_mutexattr_settype \
    pthread_mutexattr_destroy pthread_cond_clockwait pthread_mutex_clocklock \
    pthread_rwlock_rdlock pthread_rwlock_tryrdlock pthread_rwlock_timedrdlock \
    pthread_rwlock_wrlock pthread_rwlock_trywrlock pthread_rwlock_timedwrlock \
    pthread_rwlock_unlock; do
    # Only what libc.a defines (gthr-posix.h tests the clock* ones for null at run time).
    if grep -qx "${s}" <<<"${defined}"; then
      syms+=("-u ${s}")
    else
      echo "specs: ${s} not in libc.a, left weak"
    fi
  done
  "${gcc}" -dumpspecs | awk -v add="%{static|static-pie:${syms[*]}}" '
    { print }
    /^\*link:$/ { getline; print $0 " " add }' >"${dir}/specs.new"
  grep -q -- "-u pthread_join" "${dir}/specs.new"
  mv "${dir}/specs.new" "${dir}/specs"
  echo "specs: ${dir}/specs, ${#syms[@]} pthread functions required in static links"
}

stage_verify() {
  # A static C++ program with a thread, an exception, doubles and 64-bit division must run
  # under qemu's ARMv4T model, and the binary must hold no ARMv5 instruction.
  local d="${BUILD}/verify"
  rm -rf "${d}"
  mkdir -p "${d}"
  cat >"${d}/hello.cpp" <<'EOF'
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
int main(int argc, char**) {
  volatile double x = 2.0 + argc;
  volatile std::uint64_t n = 1000000007ULL * (argc + 1);
  double r = 0;
  std::thread t([&] { r = std::sqrt(x) * std::sin(x); });
  t.join();
  try {
    throw std::runtime_error("ok");
  } catch (const std::exception& e) {
    std::printf("%s %.6f %llu %s\n", e.what(), r, (unsigned long long)(n / 7),
                std::to_string(__builtin_clz(unsigned(argc) + 1)).c_str());
  }
  return 0;
}
EOF
  "${SNAKE3_ARMV4T_TARGET}-g++" -std=c++20 -O2 -static -pthread "${d}/hello.cpp" -o "${d}/hello"
  "${SNAKE3_ARMV4T_TARGET}-readelf" -A "${d}/hello" | grep -E 'Tag_CPU_arch:|Tag_ABI_FP'
  QEMU_CPU=ti925t qemu-arm "${d}/hello" | tee "${d}/out.txt"
  grep -q '^ok ' "${d}/out.txt"
  "${here}/scan-armv5.sh" "${d}/hello"
  du -sh "${SNAKE3_ARMV4T_PREFIX}" | tee "${STAMPS}/size"
}

total_start=$(date +%s)
echo "ARMv4T toolchain: target ${SNAKE3_ARMV4T_TARGET}, prefix ${SNAKE3_ARMV4T_PREFIX}"
for s in "${STAGES[@]}"; do
  if [[ -f "${STAMPS}/${s}.done" ]]; then
    echo "[$(date -u +%T)] ${s}: done earlier ($(cat "${STAMPS}/${s}.done") s), skipped"
    continue
  fi
  echo "[$(date -u +%T)] ${s}: started, log ${LOGS}/${s}.log"
  t0=$(date +%s)
  # Not in an `if`: errexit must stay in force inside the stage (bash ignores -e there).
  set +e
  (
    set -e
    "stage_${s}"
  ) >"${LOGS}/${s}.log" 2>&1
  rc=$?
  set -e
  if ((rc != 0)); then
    echo "[$(date -u +%T)] ${s}: FAILED (exit ${rc}) after $(($(date +%s) - t0)) s; log tail:"
    tail -n 25 "${LOGS}/${s}.log"
    exit 1
  fi
  t=$(($(date +%s) - t0))
  echo "${t}" >"${STAMPS}/${s}.done"
  echo "[$(date -u +%T)] ${s}: done in ${t} s"
done
echo "[$(date -u +%T)] toolchain complete; this run took $(($(date +%s) - total_start)) s"
status
