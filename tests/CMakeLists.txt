# One folder per module; each registers its gtests with snake3_add_gtest (labels: unit,
# integration, conformance, hil) and benchmarks with snake3_add_benchmark.
foreach(sub core hal dynamixel sim_bus gait firmware physics tune)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
# The pty tests' registration: RUN_SERIAL where snake3_add_gtest was given it, and an
# ENVIRONMENT only of NAME=VALUE (ctest's own JSON of the tests, read by a CMake script).
add_test(NAME test_properties
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_test_properties.cmake)
set_tests_properties(test_properties PROPERTIES LABELS "unit" TIMEOUT 60)
