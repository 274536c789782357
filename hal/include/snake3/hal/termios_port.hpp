#pragma once
// SerialPort on a TTY (or pty) through POSIX termios and ppoll() only: no third-party library.
// The serial backend of builds without libserial (SNAKE3_SERIAL_BACKEND=termios), such as the
// static ARMv4T firmware built by toolchain/armv4t/ (libserial's Debian source could be built
// there as yaml-cpp's is, but one backend on system calls alone is less to carry on a 64 MB
// board); built and tested on every host as well.
//
// open() takes the device for one owner (flock and TIOCEXCL, see tty_device.hpp; a held port
// is kBusy), refuses what is not a terminal (kNotATerminal), reports the kind of link (info()),
// saves the termios and sets raw 8N1, no flow control, VMIN = VTIME = 0, O_NONBLOCK. close()
// restores the saved termios (a failure there, on a hung-up device, is ignored: the descriptor
// and the lock are released all the same). Waiting is a ppoll() with the remaining time to the
// deadline on CLOCK_MONOTONIC (LinuxClock's time line), nanosecond resolution.
//
// Rates: 50 .. 4 000 000 bps: the termios B-constants through termios, the rest (400 000,
// 250 000, 200 000 of the AX-12's list, or the servos' exact 117 647) through termios2 BOTHER;
// a rate the driver refuses (or holds more than 3 % away) or one outside the range is kBadBaud
// and keeps the old rate. qemu-user 7.2 has no TCSETS2: under it only the constant rates can
// be set.
//
// Errors: a missing or unreadable device is kOpenFailed; POLLHUP/POLLERR/POLLNVAL, read(2)
// returning 0, EIO/ENXIO/ENODEV/EPIPE are kDisconnected (then every call fails that way until
// close()); other failures are kIo.
#include <termios.h>

#include <cstdint>
#include <utility>

#include "snake3/hal/tty_port_base.hpp"

namespace snake3::hal {

class TermiosPort final : public TtyPortBase {
 public:
  // `sys`: where sysfs and procfs are (a test's fake tree).
  explicit TermiosPort(tty::SystemPaths sys = {}) : TtyPortBase(std::move(sys)) {}
  ~TermiosPort() override;

 protected:
  SerialStatus open_impl(std::string_view path, std::uint32_t baud) override;
  void close_impl() override;
  SerialStatus set_constant_rate(speed_t speed) override;

 private:
  termios saved_{};  // the device's settings before open(), put back by close()
};

}  // namespace snake3::hal
