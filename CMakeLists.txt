cmake_minimum_required(VERSION 3.25)
project(snake3 VERSION 0.1.0 DESCRIPTION "FUM Snake-3 controller firmware" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SNAKE3_WERROR "Treat warnings as errors" OFF)
option(SNAKE3_SANITIZE "Build with ASan + UBSan" OFF)
option(SNAKE3_BUILD_TESTS "Build the test suite" ON)
option(SNAKE3_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(SNAKE3_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# `snake3 plan --plot` (PNG plots through cairo). OFF in the cross preset: the board has no use
# for plots, and cairo would bring X11, fontconfig and freetype into its bundle.
option(SNAKE3_WITH_PLOT "Build snake3 plan --plot (links cairo)" ON)

# Executables of every module land in <build>/bin (issue contract: build/bin/snake3, build/bin/dxl-sim).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Snake3Warnings)
include(Snake3Testing)
include(Snake3ColdCode)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
# CLI11 (libcli11-dev, header only): the command lines of snake3, dxl-sim and the tools.
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
# The TTY serial port of this build (hal::TtyPort, snake3/hal/tty_port.hpp): libserial (Debian's
# package) or termios (POSIX termios alone, for toolchains without libserial, such as the static
# ARMv4T build of toolchain/armv4t/; "posix" is the same choice under its former name).
set(SNAKE3_SERIAL_BACKEND "libserial" CACHE STRING "serial port backend: libserial or termios")
set_property(CACHE SNAKE3_SERIAL_BACKEND PROPERTY STRINGS libserial termios)
if(SNAKE3_SERIAL_BACKEND STREQUAL "posix")
  set(SNAKE3_SERIAL_BACKEND "termios")
endif()
if(SNAKE3_SERIAL_BACKEND STREQUAL "libserial")
  pkg_check_modules(libserial REQUIRED IMPORTED_TARGET libserial)
elseif(NOT SNAKE3_SERIAL_BACKEND STREQUAL "termios")
  message(FATAL_ERROR "SNAKE3_SERIAL_BACKEND must be libserial or termios, not '${SNAKE3_SERIAL_BACKEND}'")
endif()

if(SNAKE3_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(SNAKE3_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Dependency direction: core <- nothing; gait <- Eigen only; hal <- core, libserial (Linux
# backend); dynamixel <- hal interfaces; config <- core, gait, dynamixel units, yaml-cpp; sim_bus <-
# hal interfaces (its dxl-sim daemon and the physics adapter <- config); firmware and tools <-
# everything.
add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(drivers/dynamixel)
# The protocol conformance checks (snake3 conformance and the conformance/hil tests) <- hal, dynamixel.
add_subdirectory(conformance)
add_subdirectory(gait)
# The robot description and its YAML loading, below everything that reads it.
add_subdirectory(config)
add_subdirectory(sim_bus)
# Optional: the MuJoCo physics behind the virtual bus; nothing without libmujoco-dev.
add_subdirectory(sim_bus/physics)
add_subdirectory(firmware)
# Offline programs on top of the libraries (tools/physics: the MuJoCo comparisons).
add_subdirectory(tools)

if(SNAKE3_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# Install rules and the CPack archive (for the board: with its shared libraries and loader);
# in a cross build, the soft-float cost probe of the per-tick path (docs/soft-float.md).
include(Snake3Package)
include(Snake3SoftFloat)
# Cross builds: tests that start our programs run them through the emulator.
include(Snake3CrossTests)
