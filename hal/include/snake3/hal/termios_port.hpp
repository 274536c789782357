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

#include "snake3/hal/serial_port.hpp"
#include "snake3/hal/tty_device.hpp"

namespace snake3::hal {

class TermiosPort final : public SerialPort {
 public:
  // `sys`: where sysfs and procfs are (a test's fake tree).
  explicit TermiosPort(tty::SystemPaths sys = {}) : sys_(std::move(sys)) {}
  ~TermiosPort() override;
  TermiosPort(const TermiosPort&) = delete;
  TermiosPort& operator=(const TermiosPort&) = delete;

  [[nodiscard]] bool is_open() const override { return fd_ >= 0; }
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }

  // True when `baud` can be set on a termios port.
  [[nodiscard]] static bool supported_baud(std::uint32_t baud);

 protected:
  SerialStatus open_impl(std::string_view path, std::uint32_t baud) override;
  void close_impl() override;
  SerialStatus set_baud_impl(std::uint32_t baud) override;
  SerialCount write_impl(std::span<const std::uint8_t> bytes) override;
  SerialCount read_impl(std::span<std::uint8_t> buf, Nanos deadline) override;
  SerialStatus flush_input_impl() override;
  SerialStatus drain_output_impl() override;

 private:
  tty::SystemPaths sys_;
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  termios saved_{};  // the device's settings before open(), put back by close()
};

}  // namespace snake3::hal
