# One folder per module; each registers its gtests with snake3_add_gtest (labels: unit,
# integration, conformance, hil) and benchmarks with snake3_add_benchmark.
foreach(sub core hal dynamixel sim_bus gait firmware physics tune)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
