# snake3_hal: the interfaces (header-only; Result<T, E> from snake3_core) ...
add_library(snake3_hal INTERFACE)
target_include_directories(snake3_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(snake3_hal INTERFACE snake3_core)
target_compile_features(snake3_hal INTERFACE cxx_std_20)

# ... and snake3_hal_linux: their Linux implementations (CLOCK_MONOTONIC, sysfs GPIO, and the TTY
# serial ports). Only firmware/ (and tests) link it; drivers and sim_bus see the interfaces only.
# TermiosPort (termios + ppoll, no third-party library) is always built (its tests run on every
# host); LibSerialPort only with SNAKE3_SERIAL_BACKEND=libserial. hal::TtyPort, in the generated
# snake3/hal/tty_port.hpp, is the one this build opens devices with.
file(GLOB SNAKE3_HAL_LINUX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/linux/*.cpp)
if(SNAKE3_SERIAL_BACKEND STREQUAL "libserial")
  set(SNAKE3_TTY_PORT_HEADER "libserial_port.hpp")
  set(SNAKE3_TTY_PORT_CLASS "LibSerialPort")
else()
  list(FILTER SNAKE3_HAL_LINUX_SOURCES EXCLUDE REGEX "/libserial_port\\.cpp$")
  set(SNAKE3_TTY_PORT_HEADER "termios_port.hpp")
  set(SNAKE3_TTY_PORT_CLASS "TermiosPort")
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/tty_port.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/snake3/hal/tty_port.hpp @ONLY)

add_library(snake3_hal_linux STATIC ${SNAKE3_HAL_LINUX_SOURCES})
target_include_directories(snake3_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                   ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(snake3_hal_linux PUBLIC snake3_hal PRIVATE Threads::Threads)
if(SNAKE3_SERIAL_BACKEND STREQUAL "libserial")
  target_link_libraries(snake3_hal_linux PRIVATE PkgConfig::libserial)
  target_compile_definitions(snake3_hal_linux PUBLIC SNAKE3_HAVE_LIBSERIAL=1)
endif()
snake3_target_defaults(snake3_hal_linux)
