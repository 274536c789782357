# config/: snake3_config, the robot description and its YAML loading (schema:
# docs/architecture.md, "config"). Shared by the firmware, the simulator (dxl-sim --physics, the
# physics backend's adapter) and the tools, so it sits below all three: it links core (Result),
# the driver (the AX-12 baud rule, BusOptions), the gait library (the planner's parameter
# types) and yaml-cpp (PRIVATE), nothing above.
add_library(snake3_config STATIC
  src/bus_options.cpp
  src/config.cpp
  src/emit.cpp
  src/gait_params.cpp
  src/plan_advice.cpp
  src/terrain_plan.cpp
  src/maneuver_plan.cpp)
target_include_directories(snake3_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_config PUBLIC snake3_core snake3_dynamixel snake3_gait PRIVATE yaml-cpp)
snake3_target_defaults(snake3_config)
# Read once before a run: built for size on the board (cmake/Snake3ColdCode.cmake).
snake3_cold_code(TARGET snake3_config)
