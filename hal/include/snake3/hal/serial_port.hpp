#pragma once
// A byte-level serial port (STYLE.md habit 1): the one interface the Dynamixel bus master talks
// through. Implementations: LinuxSerialPort (libserial on a TTY, hal/src/linux) and the
// simulated ports of sim_bus/. Nothing here throws; every failure is a SerialError value.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "snake3/hal/clock.hpp"
#include "snake3/hal/result.hpp"

namespace snake3::hal {

enum class SerialError {
  kNotOpen,       // an operation on a closed port
  kOpenFailed,    // the device could not be opened (missing, permission, busy)
  kBadBaud,       // the rate cannot be set on this device
  kIo,            // a read/write/ioctl failed for another reason
  kDisconnected,  // the device went away (USB unplugged, pty master closed, hang-up)
};

[[nodiscard]] constexpr std::string_view to_string(SerialError e) {
  switch (e) {
    case SerialError::kNotOpen:
      return "port not open";
    case SerialError::kOpenFailed:
      return "open failed";
    case SerialError::kBadBaud:
      return "baud rate not supported";
    case SerialError::kIo:
      return "I/O error";
    case SerialError::kDisconnected:
      return "port disconnected";
  }
  return "unknown serial error";
}

using SerialStatus = Result<void, SerialError>;
using SerialCount = Result<std::size_t, SerialError>;

class SerialPort {
 public:
  virtual ~SerialPort() = default;

  // Opens `path` at `baud` bits per second, raw 8N1, no flow control.
  virtual SerialStatus open(std::string_view path, std::uint32_t baud) = 0;
  virtual void close() = 0;
  [[nodiscard]] virtual bool is_open() const = 0;

  // Changes the rate of an open port. Every AX-12 rate termios can set is accepted
  // (1 000 000 included).
  virtual SerialStatus set_baud(std::uint32_t baud) = 0;
  // The rate last set (what was asked for: under qemu a pty may read back 0).
  [[nodiscard]] virtual std::uint32_t baud() const = 0;

  // Queues all of `bytes` for transmission; returns how many were written (all, or an error).
  virtual SerialCount write(std::span<const std::uint8_t> bytes) = 0;
  // Reads what is available into `buf`, waiting until at least one byte arrives or `deadline`
  // (absolute time on the clock paired with this port) passes. Returns the number of bytes
  // read: 0 means the deadline passed with nothing received (not an error). Never busy-polls.
  virtual SerialCount read(std::span<std::uint8_t> buf, Nanos deadline) = 0;
  // Discards bytes received and not yet read.
  virtual SerialStatus flush_input() = 0;
  // Blocks until every queued byte has left the wire.
  virtual SerialStatus drain_output() = 0;
};

}  // namespace snake3::hal
