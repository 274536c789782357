# sim_bus/physics/: snake3_physics, the MuJoCo model of the FUM Snake-3 behind the virtual bus
# (issue 7). Optional: only when Debian's libmujoco-dev (MuJoCo 2.2.2; its CMake package also
# needs libqhull-dev) is installed. Without it the project builds and sim.backend: simple stays.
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
if(TARGET snake3_sim_bus OR EXISTS ${PROJECT_SOURCE_DIR}/sim_bus/src/chain.cpp)
  add_library(snake3_physics_bus STATIC src/physics_load_model.cpp)
  target_link_libraries(snake3_physics_bus PUBLIC snake3_physics snake3_sim_bus)
  snake3_target_defaults(snake3_physics_bus)
endif()

# The adapter from the YAML configuration (firmware/config/): a separate target so the model
# itself stays free of yaml-cpp and the config types.
if(TARGET snake3_config OR EXISTS ${PROJECT_SOURCE_DIR}/firmware/config/gait_params.cpp)
  add_library(snake3_physics_config STATIC src/from_config.cpp)
  target_link_libraries(snake3_physics_config PUBLIC snake3_physics snake3_config)
  snake3_target_defaults(snake3_physics_config)
endif()

# dxl-sim --physics (the daemon is sim_bus's; only this adds MuJoCo to it).
if(TARGET dxl-sim AND TARGET snake3_physics_bus AND TARGET snake3_physics_config)
  target_link_libraries(dxl-sim PRIVATE snake3_physics_bus snake3_physics_config)
endif()

# The comparison tool (tools/physics/) lives outside this folder but exists only with it.
if(EXISTS ${PROJECT_SOURCE_DIR}/tools/physics/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tools/physics ${PROJECT_BINARY_DIR}/tools/physics)
endif()
