# sim_bus/physics/: snake3_physics, the MuJoCo model of the FUM Snake-3 behind the virtual bus.
# Optional: only when Debian's libmujoco-dev (MuJoCo 2.2.2; its CMake package also needs
# libqhull-dev) is installed. Without it the project builds and sim.backend: simple stays.
find_package(mujoco 2.2 QUIET CONFIG)
if(NOT mujoco_FOUND)
  message(STATUS "snake3: MuJoCo not found - physics backend (snake3_physics) disabled")
  return()
endif()
message(STATUS "snake3: MuJoCo ${mujoco_VERSION} found - building snake3_physics")

add_library(snake3_physics STATIC
  src/servo_model.cpp
  src/model.cpp
  src/world.cpp)
target_include_directories(snake3_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_physics PUBLIC snake3_hal PRIVATE mujoco::mujoco)
target_compile_definitions(snake3_physics INTERFACE SNAKE3_HAVE_PHYSICS=1)
snake3_target_defaults(snake3_physics)

# The backend behind the virtual bus: the world as the chain's LoadModel (needs sim_bus).
add_library(snake3_physics_bus STATIC src/physics_load_model.cpp)
target_link_libraries(snake3_physics_bus PUBLIC snake3_physics snake3_sim_bus)
snake3_target_defaults(snake3_physics_bus)

# The adapter from the robot configuration (config/): a separate target so the model itself
# stays free of yaml-cpp and the config types. It also assembles the physics-backed bus from a
# Config (make_physics_load_model), for dxl-sim --physics and snake3's sim.backend: physics.
add_library(snake3_physics_config STATIC src/from_config.cpp)
target_link_libraries(snake3_physics_config PUBLIC snake3_physics snake3_physics_bus snake3_config)
snake3_target_defaults(snake3_physics_config)

# dxl-sim --physics (the daemon is sim_bus's; only this adds MuJoCo to it).
target_link_libraries(dxl-sim PRIVATE snake3_physics_config)

