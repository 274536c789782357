# sim_bus/: simulated AX-12 chain, in-process port and the dxl-sim daemon (target snake3_sim_bus).
# Links the hal *interfaces* and yaml-cpp only: its packet codec is its own, not the driver's.
add_library(snake3_sim_bus STATIC
  src/packet.cpp
  src/ax12_servo.cpp
  src/load_model.cpp
  src/chain.cpp
  src/chain_config.cpp
  src/virtual_bus.cpp)
target_include_directories(snake3_sim_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_sim_bus PUBLIC snake3_hal PRIVATE yaml-cpp)
snake3_target_defaults(snake3_sim_bus)
# The chain file's reader runs once: built for size on the board (cmake/Snake3ColdCode.cmake).
snake3_cold_code(SOURCES src/chain_config.cpp)

# The simple backend's body: the planner's inverse dynamics (gait/) as the chain's load model, so
# the virtual servos carry the torques a gait needs (snake3/sim/dynamics_load_model.hpp).
add_library(snake3_sim_dynamics STATIC src/dynamics_load_model.cpp)
target_link_libraries(snake3_sim_dynamics PUBLIC snake3_sim_bus snake3_gait)
snake3_target_defaults(snake3_sim_dynamics)
# Its adapter from the robot configuration (config/), apart so the model stays free of yaml-cpp
# and the config types, as sim_bus/physics does for the MuJoCo body.
add_library(snake3_sim_dynamics_config STATIC src/dynamics_from_config.cpp)
target_link_libraries(snake3_sim_dynamics_config PUBLIC snake3_sim_dynamics snake3_config)
snake3_target_defaults(snake3_sim_dynamics_config)

# build/bin/dxl-sim: the chain on a pseudo-terminal.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dxl_sim_main.cpp)
  add_executable(dxl-sim dxl_sim_main.cpp)
  # The daemon's time is hal's LinuxClock (snake3_hal_linux), the one reader of CLOCK_MONOTONIC.
  target_link_libraries(dxl-sim PRIVATE snake3_sim_bus snake3_hal_linux CLI11::CLI11 spdlog::spdlog
                                        fmt::fmt)
  snake3_target_defaults(dxl-sim)
  install(TARGETS dxl-sim RUNTIME DESTINATION bin)
endif()
