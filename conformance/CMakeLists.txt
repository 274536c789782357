# conformance/: the Protocol 1.0 conformance suite as a library over hal::SerialPort& and
# hal::Clock& (no GoogleTest, no sim_bus, no firmware): the reference vectors (vectors.hpp) and
# the checks of a chain (checks.hpp) with their report (report.hpp). Two front ends run it:
# `snake3 conformance` (firmware/src/commands/cmd_conformance.cpp) and the conformance/hil tests.
add_library(snake3_conformance STATIC src/vectors.cpp src/checks.cpp src/report.cpp)
target_include_directories(snake3_conformance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_conformance PUBLIC snake3_dynamixel snake3_hal)
snake3_target_defaults(snake3_conformance)
# On the board the suite is a maintenance command, not the control loop: built for size
# (cmake/Snake3ColdCode.cmake; docs/conformance.md, "What it costs on the board").
snake3_cold_code(TARGET snake3_conformance)
