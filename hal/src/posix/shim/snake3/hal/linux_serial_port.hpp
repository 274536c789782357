#pragma once
// Builds with SNAKE3_SERIAL_BACKEND=posix (no libserial: the static ARMv4T firmware) put this
// folder first on every target's include path (root CMakeLists.txt), so code written against
// LinuxSerialPort, the firmware and tests/hal/test_linux_serial_port.cpp included, compiles
// unchanged against the termios backend, and the libserial backend's own tests check it.
#include "snake3/hal/posix_serial_port.hpp"

namespace snake3::hal {
using LinuxSerialPort = PosixSerialPort;
}  // namespace snake3::hal
