# CMake toolchain file: snake3 for the Mini2440's ARM920T with the ARMv4T uClibc-ng toolchain
# that toolchain/armv4t/build-toolchain.sh builds from Debian's sources. Everything but the
# paths and the link mode comes from toolchain/arm-linux-gnueabi.cmake (F's), set through its
# variables:
#   SNAKE3_CROSS_PREFIX = <cache>/toolchain/bin/arm-linux-uclibcgnueabi-
#   SNAKE3_SYSROOT      = <cache>/toolchain/arm-linux-uclibcgnueabi/sysroot (uClibc-ng, the
#                         kernel headers, and the dependencies of toolchain/armv4t/build-deps.sh)
#   SNAKE3_QEMU_CPU     = ti925t (qemu's ARMv4T model: any ARMv5 instruction is SIGILL)
# <cache> is $SNAKE3_ARMV4T_DIR, default ~/.cache/snake3/armv4t (as in env.sh).
#
# Executables are linked fully static (-static, sections garbage-collected): the board then needs
# no loader or shared library of ours, and qemu-arm runs them without -L.
if(DEFINED ENV{SNAKE3_ARMV4T_DIR} AND NOT "$ENV{SNAKE3_ARMV4T_DIR}" STREQUAL "")
  set(_snake3_armv4t_dir "$ENV{SNAKE3_ARMV4T_DIR}")
else()
  set(_snake3_armv4t_dir "$ENV{HOME}/.cache/snake3/armv4t")
endif()
set(_snake3_armv4t_triple "arm-linux-uclibcgnueabi")
set(SNAKE3_CROSS_PREFIX "${_snake3_armv4t_dir}/toolchain/bin/${_snake3_armv4t_triple}-")
set(SNAKE3_SYSROOT "${_snake3_armv4t_dir}/toolchain/${_snake3_armv4t_triple}/sysroot")
set(SNAKE3_QEMU_CPU "ti925t")
set(SNAKE3_CROSS_LIBARCH "")
set(SNAKE3_CPU_FLAGS "-march=armv4t -mtune=arm920t -marm -ffunction-sections -fdata-sections")
if(NOT EXISTS "${SNAKE3_CROSS_PREFIX}g++")
  message(FATAL_ERROR "snake3 armv4t: no ${SNAKE3_CROSS_PREFIX}g++; build the toolchain with "
                      "toolchain/armv4t/build-toolchain.sh (about an hour on 2 cores)")
endif()
include("${CMAKE_CURRENT_LIST_DIR}/../arm-linux-gnueabi.cmake")

set(CMAKE_EXE_LINKER_FLAGS_INIT "-static -Wl,--gc-sections")
# Static libraries only from the sysroot (uClibc-ng's libc.a, libstdc++.a, our deps' .a).
set(CMAKE_FIND_LIBRARY_SUFFIXES ".a")
