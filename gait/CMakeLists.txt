# gait/: serpenoid gait, kinematics, Lagrange dynamics, limit checks (target snake3_gait; Eigen only).
# Pure library: no I/O, no logging, no allocation in per-sample paths, time as an argument.
add_library(snake3_gait
  src/params.cpp
  src/trajectory.cpp
  src/model.cpp
  src/locomotion.cpp
  src/plan.cpp
  src/live_gait.cpp)
target_include_directories(snake3_gait PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_gait PUBLIC Eigen3::Eigen)
snake3_target_defaults(snake3_gait)
