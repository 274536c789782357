include(GoogleTest)

# snake3_add_gtest(NAME SOURCES ... LIBS ... LABELS ...)
# One gtest executable per unit; every test in it carries the given ctest labels
# (unit, integration, conformance, hil).
function(snake3_add_gtest name)
  cmake_parse_arguments(ARG "RUN_SERIAL" "TIMEOUT" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
                                        snake3_warnings)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  # RUN_SERIAL: nothing else runs beside these tests (a pty paced by the host's scheduler, where
  # the other tests' load alone can starve the responder of the CPU for tens of milliseconds).
  set(serial FALSE)
  if(ARG_RUN_SERIAL)
    set(serial TRUE)
  endif()
  # ENVIRONMENT only when given: an empty value would take the next word (RUN_SERIAL) as the
  # environment and leave RUN_SERIAL unset.
  set(environment)
  if(ARG_ENVIRONMENT)
    set(environment ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL ${serial} ${environment})
endfunction()

# snake3_add_benchmark(NAME SOURCES ... LIBS ...) -> <build>/bench/NAME
function(snake3_add_benchmark name)
  if(NOT SNAKE3_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark benchmark::benchmark_main
                                        snake3_warnings)
endfunction()
