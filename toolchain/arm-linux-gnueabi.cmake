# CMake toolchain file: snake3 for the Mini2440 (Samsung S3C2440, ARM920T = ARMv4T, no FPU).
#
# Default: Debian 12's crossbuild-essential-armel (arm-linux-gnueabi-g++ 12.2, soft-float,
# ARMv5TE baseline) with a sysroot of our dependencies built from Debian armel packages by
# toolchain/cross-sysroot.sh (run from here when no sysroot is given, so `cmake --preset
# cross-armel` is the whole set-up). Our own code gets -march=armv4t -mtune=arm920t -marm;
# Debian's libc, libstdc++, libgcc and the loader stay ARMv5TE (see docs/building.md, "Cross build").
#
# An external ARMv4T toolchain (Buildroot or crosstool-NG SDK for arm920t) needs no edit here:
#   cmake -S . -B build-br --toolchain toolchain/arm-linux-gnueabi.cmake \
#     -DSNAKE3_CROSS_PREFIX=/opt/br/host/bin/arm-buildroot-linux-uclibcgnueabi- \
#     -DSNAKE3_SYSROOT=/opt/br/host/arm-buildroot-linux-uclibcgnueabi/sysroot \
#     -DSNAKE3_QEMU_CPU=ti925t
#
# Variables (cache or environment of the same name):
#   SNAKE3_CROSS_PREFIX  compiler prefix, a bare triple- or a path ending in triple-
#                        (default arm-linux-gnueabi-)
#   SNAKE3_SYSROOT       the target root with our dependencies (default: toolchain/cross-sysroot.sh)
#   SNAKE3_CROSS_LIBARCH multiarch folder under <sysroot>/usr/lib (default: the triple when that
#                        folder exists, else none, as in a Buildroot sysroot)
#   SNAKE3_CPU_FLAGS     flags for our own code (default -march=armv4t -mtune=arm920t -marm)
#   SNAKE3_QEMU_CPU      qemu-arm CPU model for ctest (default pxa250: ARMv5TE without VFP, so
#                        hard-float code cannot slip in; ti925t = ARMv4T for an ARMv4T toolchain)

# A sysroot given as a cache variable is not seen inside try_compile: forward ours.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES SNAKE3_CROSS_PREFIX SNAKE3_SYSROOT
     SNAKE3_CROSS_LIBARCH SNAKE3_CPU_FLAGS SNAKE3_QEMU_CPU)

macro(_snake3_cross_var name default)
  if(NOT DEFINED ${name} OR "${${name}}" STREQUAL "")
    if(DEFINED ENV{${name}} AND NOT "$ENV{${name}}" STREQUAL "")
      set(${name} "$ENV{${name}}")
    else()
      set(${name} "${default}")
    endif()
  endif()
endmacro()

_snake3_cross_var(SNAKE3_CROSS_PREFIX "arm-linux-gnueabi-")
_snake3_cross_var(SNAKE3_SYSROOT "")
_snake3_cross_var(SNAKE3_CPU_FLAGS "-march=armv4t -mtune=arm920t -marm")
_snake3_cross_var(SNAKE3_QEMU_CPU "pxa250")

if(SNAKE3_SYSROOT STREQUAL "")
  # Only the Debian default has a recipe for its sysroot; an external SDK brings its own.
  if(NOT SNAKE3_CROSS_PREFIX STREQUAL "arm-linux-gnueabi-")
    message(FATAL_ERROR "snake3 cross: SNAKE3_SYSROOT must name the sysroot of ${SNAKE3_CROSS_PREFIX}")
  endif()
  execute_process(COMMAND ${CMAKE_CURRENT_LIST_DIR}/cross-sysroot.sh
                  OUTPUT_VARIABLE _snake3_sysroot_out RESULT_VARIABLE _snake3_rc
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _snake3_rc EQUAL 0)
    message(FATAL_ERROR "snake3 cross: toolchain/cross-sysroot.sh failed (${_snake3_rc})")
  endif()
  string(REGEX REPLACE ".*\n" "" SNAKE3_SYSROOT "${_snake3_sysroot_out}")
endif()
if(NOT EXISTS "${SNAKE3_SYSROOT}/usr/include")
  message(FATAL_ERROR "snake3 cross: no sysroot at '${SNAKE3_SYSROOT}' (no usr/include)")
endif()
# Seen by try_compile projects and by the scripts ctest runs.
set(ENV{SNAKE3_SYSROOT} "${SNAKE3_SYSROOT}")
set(ENV{SNAKE3_CROSS_PREFIX} "${SNAKE3_CROSS_PREFIX}")
set(SNAKE3_SYSROOT "${SNAKE3_SYSROOT}" CACHE PATH "target root of the snake3 cross build")
set(SNAKE3_CROSS_PREFIX "${SNAKE3_CROSS_PREFIX}" CACHE STRING "cross compiler prefix")

# The triple, for the multiarch folder: the prefix's last path component less its dash.
get_filename_component(_snake3_triple "${SNAKE3_CROSS_PREFIX}" NAME)
string(REGEX REPLACE "-$" "" _snake3_triple "${_snake3_triple}")
if(NOT DEFINED SNAKE3_CROSS_LIBARCH)
  if(EXISTS "${SNAKE3_SYSROOT}/usr/lib/${_snake3_triple}")
    set(SNAKE3_CROSS_LIBARCH "${_snake3_triple}")
  else()
    set(SNAKE3_CROSS_LIBARCH "")
  endif()
endif()

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER "${SNAKE3_CROSS_PREFIX}gcc")
set(CMAKE_CXX_COMPILER "${SNAKE3_CROSS_PREFIX}g++")
set(CMAKE_SYSROOT "${SNAKE3_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${SNAKE3_SYSROOT}")
if(SNAKE3_CROSS_LIBARCH)
  set(CMAKE_LIBRARY_ARCHITECTURE "${SNAKE3_CROSS_LIBARCH}")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Soft-float EABI, ARMv4T-safe code for our objects (the ARM920T has no Thumb-2, no clz/blx,
# no ldrd/strd, no VFP). -mfloat-abi=soft is the armel default; said here for other toolchains.
set(CMAKE_C_FLAGS_INIT "${SNAKE3_CPU_FLAGS} -mfloat-abi=soft")
set(CMAKE_CXX_FLAGS_INIT "${SNAKE3_CPU_FLAGS} -mfloat-abi=soft")

# pkg-config (libserial) answers from the sysroot, never from the host.
set(_snake3_pc "${SNAKE3_SYSROOT}/usr/lib/pkgconfig:${SNAKE3_SYSROOT}/usr/share/pkgconfig")
if(SNAKE3_CROSS_LIBARCH)
  set(_snake3_pc "${SNAKE3_SYSROOT}/usr/lib/${SNAKE3_CROSS_LIBARCH}/pkgconfig:${_snake3_pc}")
endif()
set(ENV{PKG_CONFIG_LIBDIR} "${_snake3_pc}")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${SNAKE3_SYSROOT}")
set(ENV{PKG_CONFIG_PATH} "")

# ccache when present (toolchain/install-cross-deps.sh installs it): the cross build is CI's
# slowest compile, and its cache in ~/.cache/ccache outlives the work tree.
find_program(SNAKE3_CCACHE ccache)
if(SNAKE3_CCACHE AND NOT DEFINED CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${SNAKE3_CCACHE}")
endif()

# ctest runs the cross-built tests (and gtest_discover_tests lists them) through qemu-arm.
# -cpu is always given: qemu's default model accepts every instruction.
find_program(SNAKE3_QEMU_ARM qemu-arm)
if(SNAKE3_QEMU_ARM)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${SNAKE3_QEMU_ARM};-cpu;${SNAKE3_QEMU_CPU};-L;${SNAKE3_SYSROOT}")
endif()
