# tools/physics/: snake3-physics, the comparisons (forward speed, the paper's Fig. 7,
# 11 and 14, ours) driving the MuJoCo model straight from the gait's trajectory, with PNG plots
# drawn by the project's plotter (snake3_plot, firmware/plot). Built only with snake3_physics
# (libmujoco-dev), the config adapter and the plotter (cairo).
if(NOT TARGET snake3_physics_config)
  return()
endif()
if(NOT TARGET snake3_plot)
  message(STATUS "snake3: no plotter (cairo) - snake3-physics (comparison plots) disabled")
  return()
endif()
add_executable(snake3-physics main.cpp drive.cpp plot.cpp)
target_link_libraries(snake3-physics PRIVATE snake3_physics_config snake3_gait snake3_plot
                                             CLI11::CLI11)
snake3_target_defaults(snake3-physics)
