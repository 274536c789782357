# Code outside the control loop, compiled for size on the board.
#
# The ARM920T runs both of ARMv4T's instruction sets: ARM (32-bit) and Thumb (16-bit, the same
# registers, fewer operations per instruction). Thumb code is about a third smaller (the
# configuration reader 96 -> 64 KB of text, the command line 109 -> 72 KB with the ARMv4T flags)
# and somewhat slower, so on ARM targets the code that never runs in a tick — the command line,
# the configuration and its plans, the console's server, the conformance suite, maintenance, the
# plan report, the in-process simulator — is Thumb at -Os, and the tick's path (hal, the driver,
# the gait, the loop, supervision, telemetry) stays ARM at the build's own optimisation. The AAPCS
# (EABI) makes every call between the two interworking; the linker adds the veneers ARMv4T needs.
#
#   snake3_cold_code(TARGET <target>)       every source of a target
#   snake3_cold_code(SOURCES <file>...)     some sources (set in the directory of their target)
#
# SNAKE3_COLD_THUMB=OFF keeps everything ARM (the cold code is then only -Os).
option(SNAKE3_COLD_THUMB "On ARM, compile the code outside the control loop as Thumb" ON)

set(SNAKE3_COLD_FLAGS "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm" AND CMAKE_CROSSCOMPILING)
  set(SNAKE3_COLD_FLAGS -Os)
  if(SNAKE3_COLD_THUMB)
    include(CheckCXXCompilerFlag)
    check_cxx_compiler_flag(-mthumb SNAKE3_HAVE_MTHUMB)
    if(SNAKE3_HAVE_MTHUMB)
      list(PREPEND SNAKE3_COLD_FLAGS -mthumb)
    endif()
  endif()
  message(STATUS "snake3: code outside the control loop built with ${SNAKE3_COLD_FLAGS}")
endif()

function(snake3_cold_code mode)
  if(NOT SNAKE3_COLD_FLAGS)
    return()
  endif()
  if(mode STREQUAL "TARGET")
    foreach(t IN LISTS ARGN)
      target_compile_options(${t} PRIVATE ${SNAKE3_COLD_FLAGS})
    endforeach()
  elseif(mode STREQUAL "SOURCES")
    set_property(SOURCE ${ARGN} APPEND PROPERTY COMPILE_OPTIONS ${SNAKE3_COLD_FLAGS})
  else()
    message(FATAL_ERROR "snake3_cold_code(TARGET t... | SOURCES f...), not ${mode}")
  endif()
endfunction()
