// PosixSerialPort (termios + ppoll, no libserial) must behave as LinuxSerialPort does: this
// unit compiles LinuxSerialPort's own pty tests a second time, with hal/src/posix/shim first
// on the include path so that the name LinuxSerialPort means PosixSerialPort here. Data both
// ways in raw mode, deadline waits without CPU burn, sub-millisecond deadlines, flush, every
// termios AX rate and kBadBaud for the rest, and a vanished peer as kDisconnected.
#include <type_traits>

#include "snake3/hal/linux_serial_port.hpp"

static_assert(std::is_same_v<snake3::hal::LinuxSerialPort, snake3::hal::PosixSerialPort>,
              "the posix shim must be first on this test's include path");

#include "test_linux_serial_port.cpp"  // NOLINT(bugprone-suspicious-include): the same tests
