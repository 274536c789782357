#!/usr/bin/env bash
# The project's dependencies for the ARMv4T toolchain, installed into its sysroot (usr/), from
# what Debian 12's archive serves: binary packages (apt-get download) and, through a deb-src
# entry that deb-source.sh adds when missing, source packages (apt-get source):
#   eigen    libeigen3-dev: headers and CMake package, as shipped (header-only library)
#   fmt      libfmt-dev's headers, used header-only (FMT_HEADER_ONLY): its full implementation
#            is in fmt/format-inl.h. Debian's CMake package names the amd64 libfmt.so, so the
#            sysroot gets a small fmt-config.cmake of ours with fmt::fmt = fmt::fmt-header-only.
#   spdlog   libspdlog-dev's headers (the -inl.h implementation files included), header-only
#            with the external fmt above (SPDLOG_HEADER_ONLY + SPDLOG_FMT_EXTERNAL); likewise
#            with a spdlog-config.cmake of ours.
#   gtest    googletest's full source (/usr/src/googletest of the googletest package), built
#            static with the ARMv4T compiler (gtest, gtest_main, gmock, gmock_main).
#   yaml-cpp the yaml-cpp source package (0.7.0, Debian's patches applied), built static with
#            the ARMv4T compiler; CMake package yaml-cpp, target yaml-cpp, as libyaml-cpp-dev's.
#   cli11    libcli11-dev's headers and CMake package (CLI11::CLI11), as shipped: header only.
#   nlohmann-json  nlohmann-json3-dev's headers, CMake package and pkg-config file, as shipped.
#   cpp-httplib    the whole httplib.h of the cpp-httplib source package (0.11.4), header only,
#            with a pkg-config file cpp-httplib of ours; skipped when the C library has no
#            <ifaddrs.h>, which httplib.h needs (then snake3 is built without the console).
#   libserial: not built; the ARMv4T build uses hal::TermiosPort (hal/src/linux/termios_port.cpp,
#            SNAKE3_SERIAL_BACKEND=posix), which needs no library.
# Stamps and logs as in build-toolchain.sh (stamps/deps-<name>.done, logs/deps-<name>.log).
#   toolchain/armv4t/build-deps.sh [--force NAME]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=toolchain/armv4t/env.sh
source "${here}/env.sh"
readonly DEPS=(eigen fmt spdlog gtest yaml-cpp cli11 nlohmann-json cpp-httplib)
JOBS="${JOBS:-2}"
BUILD="${SNAKE3_ARMV4T_DIR}/build"
STAMPS="${BUILD}/stamps"
LOGS="${SNAKE3_ARMV4T_DIR}/logs"
DEBS="${BUILD}/debs"
NICE=(nice -n 19 ionice -c3)
SYSROOT="${SNAKE3_ARMV4T_SYSROOT}"
export PATH="${SNAKE3_ARMV4T_PREFIX}/bin:/usr/sbin:/usr/bin:/sbin:/bin"

if [[ ! -f "${SNAKE3_ARMV4T_STAMP}" ]]; then
  echo "build-deps: the ARMv4T toolchain is not complete (no ${SNAKE3_ARMV4T_STAMP});" \
    "run toolchain/armv4t/build-toolchain.sh first" >&2
  exit 1
fi
if [[ "${1:-}" == "--force" ]]; then
  rm -f "${STAMPS}/deps-${2:?--force needs a name}.done"
fi
mkdir -p "${DEBS}" "${LOGS}" "${STAMPS}"
exec 9>"${BUILD}/.lock-deps"
flock -n 9 || { echo "another build-deps.sh is running" >&2; exit 1; }

# unpack PACKAGE -> prints the folder its .deb was extracted to
unpack() {
  local pkg="$1" d="${DEBS}/$1"
  rm -rf "${d}"
  mkdir -p "${d}"
  (cd "${d}" && apt-get download "${pkg}" >/dev/null)
  dpkg-deb -x "${d}"/"${pkg}"_*.deb "${d}/x"
  echo "${d}/x"
}

# version_file NAME VERSION: a CMake package version file (SameMajorVersion).
version_file() {
  cat >"${SYSROOT}/usr/lib/cmake/$1/$1-config-version.cmake" <<VEOF
set(PACKAGE_VERSION "$2")
string(REGEX MATCH "^[0-9]+" _major "\${PACKAGE_VERSION}")
if(PACKAGE_FIND_VERSION VERSION_GREATER PACKAGE_VERSION)
  set(PACKAGE_VERSION_COMPATIBLE FALSE)
elseif(PACKAGE_FIND_VERSION AND NOT PACKAGE_FIND_VERSION_MAJOR STREQUAL _major)
  set(PACKAGE_VERSION_COMPATIBLE FALSE)
else()
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
  if(PACKAGE_FIND_VERSION STREQUAL PACKAGE_VERSION)
    set(PACKAGE_VERSION_EXACT TRUE)
  endif()
endif()
VEOF
}

dep_eigen() {
  local x
  x="$(unpack libeigen3-dev)"
  mkdir -p "${SYSROOT}/usr/include" "${SYSROOT}/usr/share"
  rm -rf "${SYSROOT}/usr/include/eigen3" "${SYSROOT}/usr/share/eigen3"
  cp -a "${x}/usr/include/eigen3" "${SYSROOT}/usr/include/"
  cp -a "${x}/usr/share/eigen3" "${SYSROOT}/usr/share/"
  ls "${SYSROOT}/usr/share/eigen3/cmake"
}

dep_fmt() {
  local x ver
  x="$(unpack libfmt-dev)"
  ver="$(dpkg-deb -f "${DEBS}"/libfmt-dev/libfmt-dev_*.deb Version | sed 's/[+-].*//')"
  rm -rf "${SYSROOT}/usr/include/fmt"
  cp -a "${x}/usr/include/fmt" "${SYSROOT}/usr/include/"
  mkdir -p "${SYSROOT}/usr/lib/cmake/fmt"
  cat >"${SYSROOT}/usr/lib/cmake/fmt/fmt-config.cmake" <<'CEOF'
# fmt from Debian's libfmt-dev headers, header-only (the ARMv4T sysroot has no libfmt.a).
get_filename_component(_fmt_root "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
if(NOT TARGET fmt::fmt-header-only)
  add_library(fmt::fmt-header-only INTERFACE IMPORTED)
  set_target_properties(fmt::fmt-header-only PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_fmt_root}/include"
    INTERFACE_COMPILE_DEFINITIONS "FMT_HEADER_ONLY=1")
  add_library(fmt::fmt INTERFACE IMPORTED)
  set_target_properties(fmt::fmt PROPERTIES INTERFACE_LINK_LIBRARIES fmt::fmt-header-only)
endif()
CEOF
  version_file fmt "${ver}"
  echo "fmt ${ver} header-only"
}

dep_spdlog() {
  local x ver
  x="$(unpack libspdlog-dev)"
  ver="$(dpkg-deb -f "${DEBS}"/libspdlog-dev/libspdlog-dev_*.deb Version | sed 's/[+-].*//;s/^[0-9]*://')"
  rm -rf "${SYSROOT}/usr/include/spdlog"
  cp -a "${x}/usr/include/spdlog" "${SYSROOT}/usr/include/"
  mkdir -p "${SYSROOT}/usr/lib/cmake/spdlog"
  cat >"${SYSROOT}/usr/lib/cmake/spdlog/spdlog-config.cmake" <<'CEOF'
# spdlog from Debian's libspdlog-dev headers, header-only, with the external header-only fmt.
include(CMakeFindDependencyMacro)
find_dependency(fmt CONFIG)
find_dependency(Threads)
get_filename_component(_spdlog_root "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
if(NOT TARGET spdlog::spdlog_header_only)
  add_library(spdlog::spdlog_header_only INTERFACE IMPORTED)
  set_target_properties(spdlog::spdlog_header_only PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_spdlog_root}/include"
    INTERFACE_COMPILE_DEFINITIONS "SPDLOG_HEADER_ONLY;SPDLOG_FMT_EXTERNAL"
    INTERFACE_LINK_LIBRARIES "fmt::fmt-header-only;Threads::Threads")
  add_library(spdlog::spdlog INTERFACE IMPORTED)
  set_target_properties(spdlog::spdlog PROPERTIES INTERFACE_LINK_LIBRARIES spdlog::spdlog_header_only)
endif()
CEOF
  version_file spdlog "${ver}"
  echo "spdlog ${ver} header-only"
}

dep_cli11() {
  # Header only; its CMake package finds the headers relative to itself, so the sysroot copy
  # of usr/share/cmake/CLI11 points at the sysroot's usr/include/CLI.
  local x
  x="$(unpack libcli11-dev)"
  mkdir -p "${SYSROOT}/usr/include" "${SYSROOT}/usr/share/cmake"
  rm -rf "${SYSROOT}/usr/include/CLI" "${SYSROOT}/usr/share/cmake/CLI11"
  cp -a "${x}/usr/include/CLI" "${SYSROOT}/usr/include/"
  cp -a "${x}/usr/share/cmake/CLI11" "${SYSROOT}/usr/share/cmake/"
  ls "${SYSROOT}/usr/share/cmake/CLI11"
}

dep_nlohmann-json() {
  # Header only; its CMake package (nlohmann_json::nlohmann_json) and pkg-config file find the
  # headers relative to themselves, so they are copied as shipped.
  local x
  x="$(unpack nlohmann-json3-dev)"
  mkdir -p "${SYSROOT}/usr/include" "${SYSROOT}/usr/share/cmake" "${SYSROOT}/usr/share/pkgconfig"
  rm -rf "${SYSROOT}/usr/include/nlohmann" "${SYSROOT}/usr/share/cmake/nlohmann_json"
  cp -a "${x}/usr/include/nlohmann" "${SYSROOT}/usr/include/"
  cp -a "${x}/usr/share/cmake/nlohmann_json" "${SYSROOT}/usr/share/cmake/"
  cp -a "${x}/usr/share/pkgconfig/nlohmann_json.pc" "${SYSROOT}/usr/share/pkgconfig/"
  ls "${SYSROOT}/usr/share/cmake/nlohmann_json"
}

dep_cpp-httplib() {
  # Not libcpp-httplib-dev: Debian builds cpp-httplib split, its header only declares what
  # libcpp-httplib.so defines, and its pkg-config file requires OpenSSL, zlib and Brotli. Debian's
  # source package (deb-source.sh) holds the whole library in one header, httplib.h, as upstream
  # ships it; that header goes into the sysroot with a pkg-config file cpp-httplib of ours
  # (firmware/CMakeLists.txt finds the console's HTTP library by that name). Plain HTTP only, as
  # the console uses it; CPPHTTPLIB_USE_POLL as in Debian's build (poll(), not select()).
  # httplib.h includes <ifaddrs.h> and calls getifaddrs(), which uClibc-ng only has when built
  # with UCLIBC_SUPPORT_AI_ADDRCONFIG (off in build-toolchain.sh's uClibc-ng, as in its
  # defconfig). Without them the header is not installed: firmware/CMakeLists.txt then finds
  # no cpp-httplib and builds snake3 without the console, instead of failing in httplib.h.
  local src ver b="${BUILD}/deps-cpp-httplib"
  rm -rf "${b}" "${SYSROOT}/usr/include/httplib.h" "${SYSROOT}/usr/lib/pkgconfig/cpp-httplib.pc"
  if [[ ! -f "${SYSROOT}/usr/include/ifaddrs.h" ]]; then
    echo "cpp-httplib: not installed, the C library has no <ifaddrs.h> (getifaddrs);" \
      "snake3 is built without the console (run --http)"
    return 0
  fi
  src="$("${here}/deb-source.sh" cpp-httplib "${b}" | tail -n 1)"
  ver="$(sed -n 's/^#define CPPHTTPLIB_VERSION "\(.*\)"/\1/p' "${src}/httplib.h")"
  [[ -n "${ver}" ]] || { echo "no CPPHTTPLIB_VERSION in ${src}/httplib.h" >&2; return 1; }
  mkdir -p "${SYSROOT}/usr/include" "${SYSROOT}/usr/lib/pkgconfig"
  cp "${src}/httplib.h" "${SYSROOT}/usr/include/httplib.h"
  cat >"${SYSROOT}/usr/lib/pkgconfig/cpp-httplib.pc" <<PEOF
# cpp-httplib ${ver} from Debian's source package, header only (toolchain/armv4t/build-deps.sh).
prefix=/usr
includedir=\${prefix}/include

Name: cpp-httplib
Description: A C++ HTTP server and client library, header only, without TLS or compression
Version: ${ver}
Libs: -pthread
Cflags: -I\${includedir} -DCPPHTTPLIB_USE_POLL
PEOF
  echo "cpp-httplib ${ver} header-only"
}

dep_gtest() {
  local x b="${BUILD}/deps-gtest"
  x="$(unpack googletest)"
  rm -rf "${b}"
  cmake -S "${x}/usr/src/googletest" -B "${b}" -G Ninja \
    --toolchain "${here}/armv4t.cmake" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="${SYSROOT}/usr" -DBUILD_GMOCK=ON -DBUILD_SHARED_LIBS=OFF \
    -Dgtest_disable_pthreads=OFF
  "${NICE[@]}" cmake --build "${b}" -j "${JOBS}"
  cmake --install "${b}"
  ls "${SYSROOT}/usr/lib"/libg*
}

dep_yaml-cpp() {
  # Debian's yaml-cpp source package (0.7.0, Debian's patches applied; deb-source.sh adds the
  # deb-src entry apt needs), built static with the ARMv4T compiler. It installs what Debian's
  # libyaml-cpp-dev does: <yaml-cpp/yaml.h>, libyaml-cpp.a and the CMake package yaml-cpp
  # (target yaml-cpp) in usr/lib/cmake/yaml-cpp. Contrib stays on, as in Debian's build.
  local src b="${BUILD}/deps-yaml-cpp"
  rm -rf "${b}"
  src="$("${here}/deb-source.sh" yaml-cpp "${b}/src" | tail -n 1)"
  cmake -S "${src}" -B "${b}/build" -G Ninja --toolchain "${here}/armv4t.cmake" \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="${SYSROOT}/usr" \
    -DYAML_BUILD_SHARED_LIBS=OFF -DYAML_CPP_BUILD_TESTS=OFF -DYAML_CPP_BUILD_TOOLS=OFF
  "${NICE[@]}" cmake --build "${b}/build" -j "${JOBS}"
  rm -rf "${SYSROOT}/usr/include/yaml-cpp" "${SYSROOT}/usr/lib/cmake/yaml-cpp"
  cmake --install "${b}/build"
  ls "${SYSROOT}/usr/lib/libyaml-cpp.a" "${SYSROOT}/usr/lib/cmake/yaml-cpp"
}

# A yaml-cpp stamp with no yaml-cpp-targets.cmake (the CMake export of yaml-cpp's own build) in
# the sysroot comes from an earlier recipe of this script: that sysroot gets yaml-cpp anew.
if [[ ! -f "${SYSROOT}/usr/lib/cmake/yaml-cpp/yaml-cpp-targets.cmake" ]]; then
  rm -f "${STAMPS}/deps-yaml-cpp.done"
fi

for d in "${DEPS[@]}"; do
  if [[ -f "${STAMPS}/deps-${d}.done" ]]; then
    echo "[$(date -u +%T)] deps ${d}: done earlier, skipped"
    continue
  fi
  echo "[$(date -u +%T)] deps ${d}: started, log ${LOGS}/deps-${d}.log"
  t0=$(date +%s)
  # Not in an `if`: errexit must stay in force inside the step (bash ignores -e there).
  set +e
  (
    set -e
    "dep_${d}"
  ) >"${LOGS}/deps-${d}.log" 2>&1
  rc=$?
  set -e
  if ((rc != 0)); then
    echo "[$(date -u +%T)] deps ${d}: FAILED (exit ${rc}) after $(($(date +%s) - t0)) s:"
    tail -n 20 "${LOGS}/deps-${d}.log"
    exit 1
  fi
  echo $(($(date +%s) - t0)) >"${STAMPS}/deps-${d}.done"
  echo "[$(date -u +%T)] deps ${d}: done in $(cat "${STAMPS}/deps-${d}.done") s"
done
