# tests/dynamixel: the Protocol 1.0 driver. One gtest per unit (scripted fake port, fake clock;
# no sim_bus), the conformance vectors (label conformance), the same run on hardware (label
# hil, skipped without SNAKE3_HIL_PORT), the libFuzzer target and the codec benchmarks.

# The conformance suite as a library over hal::SerialPort& + hal::Clock&, for sim_bus's tests
# (virtual bus, dxl-sim pty) to reuse.
add_library(snake3_conformance_suite STATIC conformance_suite.cpp)
target_include_directories(snake3_conformance_suite PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(snake3_conformance_suite PUBLIC snake3_dynamixel)
snake3_target_defaults(snake3_conformance_suite)

snake3_add_gtest(test_dxl_packet SOURCES test_packet.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_status_parser SOURCES test_status_parser.cpp LIBS snake3_dynamixel
                 LABELS unit)
snake3_add_gtest(test_dxl_error_bits SOURCES test_error_bits.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_control_table SOURCES test_control_table.cpp LIBS snake3_dynamixel
                 LABELS unit)
snake3_add_gtest(test_dxl_units SOURCES test_units.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_bus SOURCES test_bus.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_bus_timing SOURCES test_bus_timing.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_ax12 SOURCES test_ax12.cpp LIBS snake3_dynamixel LABELS unit)
snake3_add_gtest(test_dxl_conformance SOURCES test_conformance.cpp LIBS snake3_conformance_suite
                 LABELS conformance)
if(TARGET snake3_hal_linux)
  snake3_add_gtest(test_dxl_hil SOURCES test_hil.cpp
                   LIBS snake3_conformance_suite snake3_hal_linux LABELS hil)
endif()

snake3_add_benchmark(bench_codec SOURCES bench_codec.cpp LIBS snake3_dynamixel)
