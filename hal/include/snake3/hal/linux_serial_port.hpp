#pragma once
// SerialPort on a Linux TTY (or pty) through libserial's LibSerial::SerialPort.
//
// libserial opens and configures the device (raw 8N1, no flow control, exclusive access);
// waiting for bytes is a ppoll() on its file descriptor with the remaining time to the
// deadline (nanosecond resolution: poll()'s milliseconds are too coarse for 1 Mbps replies),
// so a blocked read costs no CPU. The descriptor is switched to O_NONBLOCK so read(2) after
// the wake-up never blocks. Every libserial exception is caught here and becomes a
// SerialError; nothing throws out of this class.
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
#include <string>

#include "snake3/hal/serial_port.hpp"

namespace LibSerial {
class SerialPort;
}

namespace snake3::hal {

class LinuxSerialPort final : public SerialPort {
 public:
  LinuxSerialPort();
  ~LinuxSerialPort() override;
  LinuxSerialPort(const LinuxSerialPort&) = delete;
  LinuxSerialPort& operator=(const LinuxSerialPort&) = delete;

  SerialStatus open(std::string_view path, std::uint32_t baud) override;
  void close() override;
  [[nodiscard]] bool is_open() const override;
  SerialStatus set_baud(std::uint32_t baud) override;
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }
  SerialCount write(std::span<const std::uint8_t> bytes) override;
  SerialCount read(std::span<std::uint8_t> buf, Nanos deadline) override;
  SerialStatus flush_input() override;
  SerialStatus drain_output() override;

  // True when `baud` may be set (a termios constant, or a termios2 rate in range; the driver
  // may still refuse the latter at open/set_baud, as kBadBaud).
  [[nodiscard]] static bool supported_baud(std::uint32_t baud);

 private:
  std::unique_ptr<LibSerial::SerialPort> port_;
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  bool disconnected_ = false;
};

}  // namespace snake3::hal
