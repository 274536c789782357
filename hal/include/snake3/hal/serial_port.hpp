#pragma once
// A byte-level serial port: the one interface the Dynamixel bus master talks through.
//
// The public calls are not virtual: they check the arguments and the port's state once, here,
// and then call the backend's protected hook (open_impl, read_impl, ...), so every backend is
// only its system calls. A call on a closed port is kNotOpen, an empty buffer is 0 bytes,
// and once a backend reports the device gone (mark_disconnected()) every call is
// kDisconnected until close(); none of those reach the backend.
//
// Backends: TermiosPort (termios + ppoll) and LibSerialPort (libserial) on a TTY
// (hal/src/linux; the one of this build is hal::TtyPort, snake3/hal/tty_port.hpp), and the
// simulated ports of sim_bus/. Nothing here throws; every failure is a SerialError value.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "snake3/core/result.hpp"
#include "snake3/hal/clock.hpp"

namespace snake3::hal {

enum class SerialError {
  kNotOpen,       // an operation on a closed port
  kOpenFailed,    // the device could not be opened (missing, permission)
  kBadBaud,       // the rate cannot be set on this device
  kIo,            // a read/write/ioctl failed for another reason
  kDisconnected,  // the device went away (USB unplugged, pty master closed, hang-up)
  kNotATerminal,  // the path is not a terminal (/dev/null, a regular file, a directory)
  kBusy,          // another program holds the port (flock, TIOCEXCL)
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
    case SerialError::kNotATerminal:
      return "not a terminal";
    case SerialError::kBusy:
      return "port busy";
  }
  return "unknown serial error";
}

using SerialStatus = Result<void, SerialError>;
using SerialCount = Result<std::size_t, SerialError>;

// What kind of link is behind an open port: it decides how late a reply can be.
enum class PortKind {
  kSimulated,       // an in-process or test port (no device)
  kNativeUart,      // a UART of the board (/dev/ttySAC*, /dev/ttyS*, /dev/ttyAMA*)
  kUsbSerial,       // a USB serial adapter (/dev/ttyUSB*, /dev/ttyACM*, or USB in sysfs)
  kPseudoTerminal,  // a pty (/dev/pts/*): another program on this host answers
  kOtherTerminal,   // a terminal of none of those kinds (a virtual console, ...)
};

[[nodiscard]] constexpr std::string_view to_string(PortKind k) {
  switch (k) {
    case PortKind::kSimulated:
      return "simulated";
    case PortKind::kNativeUart:
      return "native UART";
    case PortKind::kUsbSerial:
      return "USB serial adapter";
    case PortKind::kPseudoTerminal:
      return "pseudo-terminal";
    case PortKind::kOtherTerminal:
      return "terminal";
  }
  return "unknown";
}

// Found at open(): the kind, the latency the link adds to every reply beyond the wire time
// (a USB adapter's latency timer: the bus master adds it to its reply deadline), and one line
// for the start-up log (what was found or changed, what the user can do about it).
struct PortInfo {
  PortKind kind = PortKind::kSimulated;
  Nanos extra_latency{0};
  std::string note;
  // The output rate the tty driver reports back after the rate was set (termios2 c_ospeed):
  // the rate its divisor was computed for; 0 when it cannot be read (qemu-user, a test port).
  std::uint32_t driver_baud = 0;
};

class SerialPort {
 public:
  virtual ~SerialPort() = default;

  // Opens `path` at `baud` bits per second, raw 8N1, no flow control (closing first if open).
  // A rate of 0 is kBadBaud.
  SerialStatus open(std::string_view path, std::uint32_t baud) {
    if (baud == 0) return fail(SerialError::kBadBaud);
    close();
    open_error_.clear();
    info_ = PortInfo{};
    return open_impl(path, baud);
  }
  void close() {
    usable_ = false;
    if (is_open()) close_impl();
    disconnected_ = false;
  }
  [[nodiscard]] virtual bool is_open() const = 0;

  // Changes the rate of an open port. Every AX-12 rate termios can set is accepted
  // (1 000 000 included). 0 is kBadBaud.
  SerialStatus set_baud(std::uint32_t baud) {
    if (auto s = usable(); !s) return s;
    if (baud == 0) return fail(SerialError::kBadBaud);
    return set_baud_impl(baud);
  }
  // The rate last set (what was asked for: under qemu a pty may read back 0).
  [[nodiscard]] virtual std::uint32_t baud() const = 0;

  // Queues all of `bytes` for transmission; returns how many were written (all, or an error).
  SerialCount write(std::span<const std::uint8_t> bytes) {
    if (auto s = usable(); !s) return fail(s.error());
    if (bytes.empty()) return std::size_t{0};
    return write_impl(bytes);
  }
  // Reads what is available into `buf`, waiting until at least one byte arrives or `deadline`
  // (absolute time on the clock paired with this port) passes. Returns the number of bytes
  // read: 0 means the deadline passed with nothing received (not an error). Never busy-polls.
  SerialCount read(std::span<std::uint8_t> buf, Nanos deadline) {
    if (auto s = usable(); !s) return fail(s.error());
    if (buf.empty()) return std::size_t{0};
    return read_impl(buf, deadline);
  }
  // Discards bytes received and not yet read.
  SerialStatus flush_input() {
    if (auto s = usable(); !s) return s;
    return flush_input_impl();
  }
  // Blocks until every queued byte has left the wire.
  SerialStatus drain_output() {
    if (auto s = usable(); !s) return s;
    return drain_output_impl();
  }

  // The kind of the port opened last (kSimulated for ports that are not a device).
  [[nodiscard]] const PortInfo& info() const { return info_; }
  // Why the last open() failed, in one line naming the path ("/dev/null is not a terminal",
  // "/dev/ttyUSB0: port busy (held by PID 812)"); empty when the backend said nothing more
  // than the SerialError.
  [[nodiscard]] const std::string& open_error() const { return open_error_; }

 protected:
  SerialPort() = default;
  SerialPort(const SerialPort&) = default;
  SerialPort& operator=(const SerialPort&) = default;

  // The backend's system calls. Called only as documented above: open_impl on a closed port
  // with baud > 0; close_impl on an open one; the others on an open, connected port with a
  // non-empty buffer.
  virtual SerialStatus open_impl(std::string_view path, std::uint32_t baud) = 0;
  virtual void close_impl() = 0;
  virtual SerialStatus set_baud_impl(std::uint32_t baud) = 0;
  virtual SerialCount write_impl(std::span<const std::uint8_t> bytes) = 0;
  virtual SerialCount read_impl(std::span<std::uint8_t> buf, Nanos deadline) = 0;
  virtual SerialStatus flush_input_impl() = 0;
  virtual SerialStatus drain_output_impl() = 0;

  // For backends: the device went away; every call fails so until close().
  void mark_disconnected() {
    disconnected_ = true;
    usable_ = false;
  }
  // For backends, in open_impl: what was found, and why an open failed.
  void set_info(PortInfo info) { info_ = std::move(info); }
  void set_open_error(std::string why) { open_error_ = std::move(why); }

 private:
  // The state is asked of the backend (is_open(), a virtual call) until it is found usable, and
  // then remembered until close() or mark_disconnected(): a transaction makes four of these
  // calls. (A backend's fd is closed only by close_impl, which only close() calls.)
  [[nodiscard]] SerialStatus usable() const {
    if (usable_) return {};
    if (!is_open()) return fail(SerialError::kNotOpen);
    if (disconnected_) return fail(SerialError::kDisconnected);
    usable_ = true;
    return {};
  }

  mutable bool usable_ = false;
  bool disconnected_ = false;
  PortInfo info_;
  std::string open_error_;
};

}  // namespace snake3::hal
