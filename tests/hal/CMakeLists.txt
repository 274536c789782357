# tests/hal: the SerialPort contract every backend inherits, and the Linux backends against real
# kernel objects (a pty pair, CLOCK_MONOTONIC, sysfs- and procfs-shaped directories).
snake3_add_gtest(test_serial_port SOURCES test_serial_port.cpp LIBS snake3_hal LABELS unit)
snake3_add_gtest(test_tty_ports SOURCES test_tty_ports.cpp LIBS snake3_hal_linux LABELS unit)
snake3_add_gtest(test_tty_device SOURCES test_tty_device.cpp LIBS snake3_hal_linux LABELS unit)
snake3_add_gtest(test_linux_clock SOURCES test_linux_clock.cpp LIBS snake3_hal_linux LABELS unit)
snake3_add_gtest(test_sysfs_direction_pin SOURCES test_sysfs_direction_pin.cpp
                 LIBS snake3_hal_linux LABELS unit)
