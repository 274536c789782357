#pragma once
// The file-descriptor half of a serial port, shared by LibSerialPort (libserial configures the
// tty) and TermiosPort (termios configures it): once the fd is open and raw, writing all bytes
// and reading with a deadline are the same poll()-based code. Private to hal/src. Deadlines are
// on CLOCK_MONOTONIC, read through monotonic_now() (linux_clock.hpp), LinuxClock's time line.
#include <ctime>
#include <span>

#include "snake3/hal/serial_port.hpp"

namespace snake3::hal::fdio {

// A relative duration as a timespec for ppoll(); negative becomes zero.
[[nodiscard]] timespec to_timespec(Nanos d);
// errno values meaning the device went away (USB unplugged, pty master closed, hang-up).
[[nodiscard]] bool is_disconnect_errno(int e);

// Writes all of `bytes` to the non-blocking `fd`, waiting (bounded, 1 s without progress) for
// room when the queue is full. Sets `disconnected` when the device went away.
SerialCount write_all(int fd, std::span<const std::uint8_t> bytes, bool& disconnected);
// Waits in ppoll() until at least one byte arrives or `deadline` (monotonic) passes; returns the
// bytes read, 0 at the deadline. Never busy-polls. Sets `disconnected` on a hang-up.
SerialCount read_some(int fd, std::span<std::uint8_t> buf, Nanos deadline, bool& disconnected);

}  // namespace snake3::hal::fdio
