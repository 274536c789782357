# gait/: serpenoid gait, kinematics, Lagrange dynamics, limit checks (target snake3_gait; Eigen only).
# Pure library: no I/O, no logging, no allocation in per-sample paths, time as an argument.
add_library(snake3_gait
  src/params.cpp
  src/trajectory.cpp
  src/model.cpp
  src/locomotion.cpp
  src/plan.cpp
  src/live_gait.cpp
  src/terrain.cpp
  src/crossing.cpp
  src/head_lift.cpp
  src/crossing_schedule.cpp
  src/crossing_run.cpp)
target_include_directories(snake3_gait PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_gait PUBLIC Eigen3::Eigen)
snake3_target_defaults(snake3_gait)
# The planners run before a run or beside it (the console's planner), never in a tick: built for
# size on the board (cmake/Snake3ColdCode.cmake). What the tick samples (the live gait, the
# trajectory, the crossing's schedule, the head lift's pose) and the dynamics model keep the
# build's own flags.
snake3_cold_code(SOURCES src/params.cpp src/plan.cpp src/terrain.cpp src/crossing.cpp
                 src/crossing_run.cpp)

# libFuzzer target for the planner's parameters (fuzz preset: clang++-14): the gait's sources are
# compiled into the target so that they carry the fuzzer's coverage instrumentation. Defined
# here, not under tests/, because the fuzz preset builds without the test suite.
if(SNAKE3_BUILD_FUZZERS)
  add_executable(fuzz_gait_plan
    ${PROJECT_SOURCE_DIR}/tests/gait/fuzz_gait_plan.cpp
    src/params.cpp
    src/trajectory.cpp
    src/model.cpp
    src/locomotion.cpp
    src/plan.cpp
    src/live_gait.cpp
    src/crossing_schedule.cpp)
  target_include_directories(fuzz_gait_plan PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(fuzz_gait_plan PRIVATE Eigen3::Eigen)
  target_compile_options(fuzz_gait_plan PRIVATE -fsanitize=fuzzer,address,undefined
                                                -fno-sanitize-recover=undefined)
  target_link_options(fuzz_gait_plan PRIVATE -fsanitize=fuzzer,address,undefined)
  snake3_target_defaults(fuzz_gait_plan)
endif()
