# tests/hal: the Linux backends against real kernel objects (a pty pair, CLOCK_MONOTONIC, a
# sysfs-shaped directory).
if(TARGET snake3_hal_linux)
  snake3_add_gtest(test_linux_serial_port SOURCES test_linux_serial_port.cpp LIBS snake3_hal_linux
                   LABELS unit)
  snake3_add_gtest(test_linux_clock SOURCES test_linux_clock.cpp LIBS snake3_hal_linux LABELS unit)
  snake3_add_gtest(test_sysfs_direction_pin SOURCES test_sysfs_direction_pin.cpp
                   LIBS snake3_hal_linux LABELS unit)
endif()
