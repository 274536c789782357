# tests/hal: the Linux backends against real kernel objects (a pty pair, CLOCK_MONOTONIC, a
# sysfs-shaped directory).
if(TARGET snake3_hal_linux)
  snake3_add_gtest(test_linux_serial_port SOURCES test_linux_serial_port.cpp LIBS snake3_hal_linux
                   LABELS unit)
  snake3_add_gtest(test_linux_clock SOURCES test_linux_clock.cpp LIBS snake3_hal_linux LABELS unit)
  snake3_add_gtest(test_sysfs_direction_pin SOURCES test_sysfs_direction_pin.cpp
                   LIBS snake3_hal_linux LABELS unit)
endif()

# The termios backend (hal/src/posix) against the same pty tests as the libserial one.
if(TARGET snake3_hal_posix AND TARGET snake3_hal_linux)
  snake3_add_gtest(test_posix_serial_port SOURCES test_posix_serial_port.cpp
                   LIBS snake3_hal_posix snake3_hal_linux LABELS unit)
  target_include_directories(test_posix_serial_port BEFORE PRIVATE
                             ${PROJECT_SOURCE_DIR}/hal/src/posix/shim)
endif()
