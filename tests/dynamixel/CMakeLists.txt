# tests/dynamixel: the Protocol 1.0 driver. One gtest per unit (scripted fake port, fake clock;
# no sim_bus), the conformance vectors (label conformance), the same run on hardware (label
# hil, skipped without SNAKE3_HIL_PORT), the libFuzzer target and the codec benchmarks.

# The conformance suite is the library conformance/ (snake3_conformance): the same code as
# `snake3 conformance`.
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
snake3_add_gtest(test_dxl_conformance SOURCES test_conformance.cpp LIBS snake3_conformance
                 LABELS conformance)
if(TARGET snake3_hal_linux)
  snake3_add_gtest(test_dxl_hil SOURCES test_hil.cpp
                   LIBS snake3_conformance snake3_hal_linux LABELS hil)
endif()

snake3_add_benchmark(bench_codec SOURCES bench_codec.cpp LIBS snake3_dynamixel)

# This driver beside ROBOTIS' DynamixelSDK on the same in-memory line (bench_vs_sdk.cpp says what
# each side includes). The SDK is not part of this repository: point CMake at a checkout with
# -DSNAKE3_DXL_SDK_DIR=/path/to/DynamixelSDK (its c++/ sources are compiled here, unchanged).
set(SNAKE3_DXL_SDK_DIR "" CACHE PATH "A DynamixelSDK checkout for bench_vs_sdk (optional)")
set(_dxl_sdk ${SNAKE3_DXL_SDK_DIR}/c++)
if(SNAKE3_DXL_SDK_DIR AND EXISTS ${_dxl_sdk}/src/dynamixel_sdk/protocol1_packet_handler.cpp
   AND SNAKE3_BUILD_BENCHMARKS)
  add_library(snake3_dxl_sdk_p1 STATIC ${_dxl_sdk}/src/dynamixel_sdk/protocol1_packet_handler.cpp)
  target_include_directories(snake3_dxl_sdk_p1 SYSTEM PUBLIC ${_dxl_sdk}/include
                             ${_dxl_sdk}/include/dynamixel_sdk)
  target_compile_options(snake3_dxl_sdk_p1 PRIVATE -w)
  snake3_add_benchmark(bench_vs_sdk SOURCES bench_vs_sdk.cpp LIBS snake3_dynamixel snake3_dxl_sdk_p1)
  target_include_directories(bench_vs_sdk PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
elseif(SNAKE3_DXL_SDK_DIR)
  message(STATUS "bench_vs_sdk: skipped (no DynamixelSDK C++ sources under ${SNAKE3_DXL_SDK_DIR})")
else()
  message(STATUS "bench_vs_sdk: skipped (-DSNAKE3_DXL_SDK_DIR=<a DynamixelSDK checkout> builds it)")
endif()
