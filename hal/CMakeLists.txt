# snake3_hal: the interfaces (header-only, no dependencies) ...
add_library(snake3_hal INTERFACE)
target_include_directories(snake3_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(snake3_hal INTERFACE cxx_std_20)

# ... and snake3_hal_linux: their Linux implementations (libserial TTY, CLOCK_MONOTONIC, GPIO).
# Only firmware/ (and tests) link the backend; drivers and sim_bus see the interfaces only.
# snake3_hal_posix: PosixSerialPort, the same contract on termios + ppoll() alone (no
# third-party library). Always built (its tests run on the host); with
# SNAKE3_SERIAL_BACKEND=posix it replaces libserial inside snake3_hal_linux.
add_library(snake3_hal_posix STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/posix/posix_serial_port.cpp
                                    ${CMAKE_CURRENT_SOURCE_DIR}/src/posix/fd_io.cpp
                                    ${CMAKE_CURRENT_SOURCE_DIR}/src/posix/custom_baud.cpp)
target_include_directories(snake3_hal_posix PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_hal_posix PUBLIC snake3_hal)
snake3_target_defaults(snake3_hal_posix)

file(GLOB SNAKE3_HAL_LINUX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/linux/*.cpp)
if(SNAKE3_SERIAL_BACKEND STREQUAL "posix")
  list(FILTER SNAKE3_HAL_LINUX_SOURCES EXCLUDE REGEX "/linux_serial_port\\.cpp$")
endif()
if(SNAKE3_HAL_LINUX_SOURCES)
  add_library(snake3_hal_linux STATIC ${SNAKE3_HAL_LINUX_SOURCES})
  target_include_directories(snake3_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(snake3_hal_linux PUBLIC snake3_hal PRIVATE Threads::Threads)
  if(SNAKE3_SERIAL_BACKEND STREQUAL "posix")
    target_link_libraries(snake3_hal_linux PUBLIC snake3_hal_posix)
  else()
    # libserial configures the tty; the fd I/O (src/posix/fd_io) is shared with PosixSerialPort.
    target_link_libraries(snake3_hal_linux PRIVATE PkgConfig::libserial snake3_hal_posix)
  endif()
  snake3_target_defaults(snake3_hal_linux)
endif()
