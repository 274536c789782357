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
// Rates: every rate with a termios B-constant that libserial knows (50 .. 4 000 000). Of the
// AX-12's documented rates, 1 000 000, 500 000, 115 200 (servo 117 647), 57 600 (57 143),
// 19 200 (19 231) and 9 600 (9 615) can be set; 400 000, 250 000 and 200 000 have no termios
// constant and give kBadBaud.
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

  // True when `baud` can be set on a termios port.
  [[nodiscard]] static bool supported_baud(std::uint32_t baud);

 private:
  std::unique_ptr<LibSerial::SerialPort> port_;
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  bool disconnected_ = false;
};

}  // namespace snake3::hal
