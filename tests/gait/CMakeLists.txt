# gait/ validation (issue 4): one test file per unit, all label unit.
snake3_add_gtest(test_gait_trajectory SOURCES test_trajectory.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_model SOURCES test_model.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_locomotion SOURCES test_locomotion.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_plan SOURCES test_plan.cpp LIBS snake3_gait LABELS unit)
snake3_add_gtest(test_gait_no_alloc SOURCES test_no_alloc.cpp LIBS snake3_gait LABELS unit)
snake3_add_benchmark(bench_gait SOURCES bench_gait.cpp LIBS snake3_gait)
