#pragma once
// SerialPort on a TTY (or pty) through POSIX termios and ppoll() only: the serial backend of
// builds without libserial (SNAKE3_SERIAL_BACKEND=posix), such as the static ARMv4T firmware
// built by toolchain/armv4t/, for which Debian serves no libserial source.
//
// It behaves as LinuxSerialPort does, error for error: open() takes the device exclusively
// (TIOCEXCL), saves its termios and sets raw 8N1, no flow control, VMIN = VTIME = 0, and
// O_NONBLOCK; close() restores the saved termios (a failure there, on a hung-up device, is
// ignored: the descriptor is released all the same). Waiting is a ppoll() with the remaining
// time to the deadline on CLOCK_MONOTONIC (LinuxClock's time line), nanosecond resolution.
//
// Rates: as LinuxSerialPort, 50 .. 4 000 000 bps: the termios B-constants through termios,
// the rest (400 000, 250 000, 200 000 of the AX-12's list) through termios2 BOTHER; a rate the
// driver refuses (or holds more than 3 % away) or one outside the range is kBadBaud and keeps
// the old rate.
//
// Errors: a missing, busy or non-tty device is kOpenFailed; a rate the driver refuses is
// kBadBaud; POLLHUP/POLLERR/POLLNVAL, read(2) returning 0, EIO/ENXIO/ENODEV/EPIPE are
// kDisconnected (then every call fails that way until close()); other failures are kIo.
#include <termios.h>

#include <cstdint>

#include "snake3/hal/serial_port.hpp"

namespace snake3::hal {

class PosixSerialPort final : public SerialPort {
 public:
  PosixSerialPort() = default;
  ~PosixSerialPort() override;
  PosixSerialPort(const PosixSerialPort&) = delete;
  PosixSerialPort& operator=(const PosixSerialPort&) = delete;

  SerialStatus open(std::string_view path, std::uint32_t baud) override;
  void close() override;
  [[nodiscard]] bool is_open() const override;
  SerialStatus set_baud(std::uint32_t baud) override;
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }
  SerialCount write(std::span<const std::uint8_t> bytes) override;
  SerialCount read(std::span<std::uint8_t> buf, Nanos deadline) override;
  SerialStatus flush_input() override;
  SerialStatus drain_output() override;

  // True when `baud` can be set on a termios port.
  [[nodiscard]] static bool supported_baud(std::uint32_t baud);

 private:
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  bool disconnected_ = false;
  termios saved_{};  // the device's settings before open(), put back by close()
};

}  // namespace snake3::hal
