# gait/ validation: one test file per unit, all label unit.
snake3_add_gtest(test_gait_trajectory SOURCES test_trajectory.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_model SOURCES test_model.cpp LIBS snake3_gait LABELS unit)
if(CMAKE_CROSSCOMPILING AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # arm-linux-gnueabi-g++ 12 at -O2 raises -Wnull-dereference / -Wmaybe-uninitialized inside
  # Eigen's SelfAdjointEigenSolver and redux (Redux.h:202, MathFunctions.h:1511) once they are
  # inlined into this test: a known false positive of GCC 12's late warnings on a dynamic-size
  # matrix, not seen on x86-64. Only this test calls eigenvalues(); the library stays strict.
  set_source_files_properties(test_model.cpp PROPERTIES
    COMPILE_OPTIONS "-Wno-null-dereference;-Wno-maybe-uninitialized")
endif()
snake3_add_gtest(test_gait_locomotion SOURCES test_locomotion.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_plan SOURCES test_plan.cpp LIBS snake3_gait LABELS unit TIMEOUT 600)
snake3_add_gtest(test_gait_plan_bounds SOURCES test_plan_bounds.cpp LIBS snake3_gait LABELS unit)
# The brute-force comparison takes minutes under qemu-arm (the cross suite).
snake3_add_gtest(test_gait_check SOURCES test_check.cpp LIBS snake3_gait LABELS unit TIMEOUT 900)
snake3_add_gtest(test_gait_no_alloc SOURCES test_no_alloc.cpp LIBS snake3_gait LABELS unit)
snake3_add_benchmark(bench_gait SOURCES bench_gait.cpp LIBS snake3_gait)
snake3_add_gtest(test_gait_live SOURCES test_live_gait.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_terrain SOURCES test_terrain.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_head_lift SOURCES test_head_lift.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_crossing_run SOURCES test_crossing_run.cpp LIBS snake3_gait LABELS unit)
