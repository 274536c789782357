# tools/physics/: snake3-physics, the comparisons (forward speed, the paper's Fig. 7,
# 11 and 14, ours) driving the MuJoCo model straight from the gait's trajectory, with PNG plots
# (cairo). Built only with snake3_physics (libmujoco-dev) and the config adapter.
if(NOT TARGET snake3_physics_config)
  return()
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(physics_cairo QUIET IMPORTED_TARGET cairo)
if(NOT physics_cairo_FOUND)
  message(STATUS "snake3: cairo not found - snake3-physics (comparison plots) disabled")
  return()
endif()
add_executable(snake3-physics main.cpp drive.cpp plot.cpp)
target_link_libraries(snake3-physics PRIVATE snake3_physics_config snake3_gait CLI11::CLI11
                                             PkgConfig::physics_cairo)
snake3_target_defaults(snake3-physics)
