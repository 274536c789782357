# drivers/dynamixel: Dynamixel Protocol 1.0 codec, AX-12 control table, bus master (target
# snake3_dynamixel). Depends on the hal interfaces only, never on a backend.
add_library(snake3_dynamixel STATIC
  src/ax12.cpp
  src/bus.cpp
  src/error_bits.cpp
  src/joint_map.cpp
  src/packet.cpp
  src/status_parser.cpp
  src/units.cpp
  src/wire_budget.cpp)
target_include_directories(snake3_dynamixel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_dynamixel PUBLIC snake3_hal)
snake3_target_defaults(snake3_dynamixel)

# libFuzzer target for the status parser (fuzz preset: clang++-14). The parser's sources are
# compiled into the target itself so that they carry the fuzzer's coverage instrumentation.
# Defined here, not under tests/, because the fuzz preset builds without the test suite.
if(SNAKE3_BUILD_FUZZERS)
  add_executable(fuzz_status_parser
    ${PROJECT_SOURCE_DIR}/tests/dynamixel/fuzz_status_parser.cpp
    src/status_parser.cpp
    src/error_bits.cpp
    src/packet.cpp)
  target_include_directories(fuzz_status_parser PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(fuzz_status_parser PRIVATE snake3_hal)
  target_compile_options(fuzz_status_parser PRIVATE -fsanitize=fuzzer,address,undefined
                                                    -fno-sanitize-recover=undefined)
  target_link_options(fuzz_status_parser PRIVATE -fsanitize=fuzzer,address,undefined)
  snake3_target_defaults(fuzz_status_parser)
endif()
