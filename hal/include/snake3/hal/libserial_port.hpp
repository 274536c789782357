#pragma once
// SerialPort on a Linux TTY (or pty) through libserial's LibSerial::SerialPort: the serial
// backend of builds with Debian's libserial (SNAKE3_SERIAL_BACKEND=libserial, the default).
//
// Before libserial sees the path, the device is taken for one owner and checked as
// TermiosPort does (tty_device.hpp: flock, kBusy for a held port, kNotATerminal for what is no
// terminal, the kind of link in info()): that descriptor is kept as the lock. libserial then
// opens and configures the device (raw 8N1, no flow control, TIOCEXCL); waiting for bytes is
// a ppoll() on its descriptor with the remaining time to the deadline (nanosecond resolution:
// poll()'s milliseconds are too coarse for 1 Mbps replies), so a blocked read costs no CPU.
// The descriptor is switched to O_NONBLOCK so read(2) after the wake-up never blocks. Every
// libserial exception is caught here and becomes a SerialError; nothing throws out of this
// class.
//
// Deadlines are on CLOCK_MONOTONIC, the time line of LinuxClock.
//
// Rates: 50 .. 4 000 000 bps. Those with a termios B-constant (1 000 000, 500 000, 115 200,
// 57 600, ...) through libserial; the rest (the AX-12's 400 000, 250 000, 200 000, or the
// servos' exact 117 647) through Linux's termios2 BOTHER, which hands the number to the tty
// driver (the S3C2440's divisor, a USB adapter's prescaler). A rate the driver refuses, or
// holds more than 3 % away, is kBadBaud; so is one outside the range. qemu-user 7.2 has no
// TCSETS2: under it only the constant rates can be set.
//
// Disconnection: POLLHUP/POLLERR, read(2) returning 0 or EIO (a USB adapter unplugged, the pty
// master closed) are kDisconnected; the port then stays open until close() but every call
// fails cleanly.
#include <cstdint>
#include <memory>

#include "snake3/hal/tty_port_base.hpp"

namespace LibSerial {
class SerialPort;
}

namespace snake3::hal {

class LibSerialPort final : public TtyPortBase {
 public:
  // `sys`: where sysfs and procfs are (a test's fake tree).
  explicit LibSerialPort(tty::SystemPaths sys = {});
  ~LibSerialPort() override;

 protected:
  SerialStatus open_impl(std::string_view path, std::uint32_t baud) override;
  void close_impl() override;
  SerialStatus set_constant_rate(speed_t speed) override;

 private:
  std::unique_ptr<LibSerial::SerialPort> port_;
  int lock_fd_ = -1;  // the descriptor holding the flock; libserial's is fd()
};

}  // namespace snake3::hal
