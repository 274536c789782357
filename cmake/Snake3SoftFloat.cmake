# snake3-softfloat-probe (cross builds only, option SNAKE3_SOFTFLOAT_PROBE): counts the soft-float
# helper and libm calls of the per-tick path (toolchain/softfloat/, docs/soft-float.md). It is
# built from the firmware's own objects, linked with an ld --wrap counter for every symbol of
# softfloat_symbols.def; ctest runs its gait-path figure under qemu-arm with a cycle budget.
option(SNAKE3_SOFTFLOAT_PROBE "Build the soft-float cost probe (cross builds)" OFF)
if(NOT SNAKE3_SOFTFLOAT_PROBE OR NOT CMAKE_CROSSCOMPILING)
  return()
endif()
if(NOT TARGET snake3_app OR NOT TARGET snake3_gait OR NOT TARGET snake3_dynamixel)
  message(STATUS "softfloat probe: needs snake3_app, snake3_gait, snake3_dynamixel; not built")
  return()
endif()
enable_language(ASM)

set(_sf_dir ${PROJECT_SOURCE_DIR}/toolchain/softfloat)
file(STRINGS ${_sf_dir}/softfloat_symbols.def _sf_lines REGEX "^X\\(")
set(_sf_wrap)
foreach(l IN LISTS _sf_lines)
  string(REGEX REPLACE "^X\\(([A-Za-z0-9_]+)\\).*" "\\1" sym "${l}")
  list(APPEND _sf_wrap "LINKER:--wrap=${sym}")
endforeach()

# The wrappers: an object library of their own, without the C++ warning set.
add_library(snake3_softfloat_wrap OBJECT ${_sf_dir}/softfloat_wrap.S)
target_include_directories(snake3_softfloat_wrap PRIVATE ${_sf_dir})
set_source_files_properties(${_sf_dir}/softfloat_wrap.S PROPERTIES COMPILE_OPTIONS
                            "-x;assembler-with-cpp")
add_executable(snake3-softfloat-probe ${_sf_dir}/softfloat_probe.cpp
                                      $<TARGET_OBJECTS:snake3_softfloat_wrap>)
target_include_directories(snake3-softfloat-probe PRIVATE ${_sf_dir}
                                                          ${PROJECT_SOURCE_DIR}/firmware/src)
target_link_libraries(snake3-softfloat-probe PRIVATE snake3_app)
target_link_options(snake3-softfloat-probe PRIVATE ${_sf_wrap})
snake3_target_defaults(snake3-softfloat-probe)

if(SNAKE3_BUILD_TESTS)
  # The gait path must stay well inside the 10 ms tick on the ARM920T (see docs/soft-float.md).
  add_test(NAME softfloat_gait_path COMMAND snake3-softfloat-probe gait --ticks 500 --budget 0.10)
  set_tests_properties(softfloat_gait_path PROPERTIES LABELS "unit;softfloat" TIMEOUT 120)
endif()
