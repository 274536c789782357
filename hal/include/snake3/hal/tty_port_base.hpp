#pragma once
// What the two TTY backends, LibSerialPort and TermiosPort, have in common: one copy of it, so
// the backends differ only in the calls that really differ (how the device is configured, how
// a B-constant rate is set, how the device is let go).
//
// Shared: the rates (the termios B-constants of Linux, and every other rate in 50 .. 4 000 000
// bps through termios2 BOTHER, custom_baud.hpp), taking the device for one owner before it is
// configured (tty_device.hpp: flock, TIOCEXCL, kBusy, kNotATerminal), the kind of link found at
// open (info()), and the data path once the descriptor is raw and non-blocking: writing all
// bytes and reading until a deadline on CLOCK_MONOTONIC (fd_io.hpp, ppoll() with nanosecond
// resolution).
#include <termios.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "snake3/hal/serial_port.hpp"
#include "snake3/hal/tty_device.hpp"

namespace snake3::hal {

class TtyPortBase : public SerialPort {
 public:
  TtyPortBase(const TtyPortBase&) = delete;
  TtyPortBase& operator=(const TtyPortBase&) = delete;
  TtyPortBase(TtyPortBase&&) = delete;
  TtyPortBase& operator=(TtyPortBase&&) = delete;
  ~TtyPortBase() override = default;

  [[nodiscard]] bool is_open() const final { return fd_ >= 0; }
  [[nodiscard]] std::uint32_t baud() const final { return baud_; }

  // True when `baud` may be asked for: a termios B-constant, or a termios2 rate in range (the
  // driver may still refuse the latter at open/set_baud, as kBadBaud).
  [[nodiscard]] static bool supported_baud(std::uint32_t baud);

 protected:
  explicit TtyPortBase(tty::SystemPaths sys) : sys_(std::move(sys)) {}

  // The termios B-constant of `bps`, or none when the rate needs termios2.
  [[nodiscard]] static std::optional<speed_t> constant_rate(std::uint32_t bps);

  // The start of open_impl(): refuses a rate no UART can be set to, then opens `path` for one
  // owner (tty::open_exclusive; TIOCEXCL when `set_exclusive`). Returns the locked descriptor;
  // on failure the open error is set and nothing is left open.
  [[nodiscard]] Result<int, SerialError> claim(const std::string& path, std::uint32_t baud,
                                               bool set_exclusive);
  // Sets a rate that has no B-constant on the open `fd` (termios2). False when the driver
  // refuses it.
  [[nodiscard]] static bool set_custom_rate(int fd, std::uint32_t bps);
  // The end of a successful open_impl(): the raw, non-blocking `fd` now carries the data at
  // `baud`; the kind of link is found.
  void opened(const std::string& path, int fd, std::uint32_t baud);
  // The end of close_impl().
  void closed() { fd_ = -1; }
  [[nodiscard]] int fd() const { return fd_; }

  // set_baud_impl()'s backend part: the open device to the B-constant `speed`.
  [[nodiscard]] virtual SerialStatus set_constant_rate(speed_t speed) = 0;

  SerialStatus set_baud_impl(std::uint32_t baud) final;
  SerialCount write_impl(std::span<const std::uint8_t> bytes) final;
  SerialCount read_impl(std::span<std::uint8_t> buf, Nanos deadline) final;
  // tcflush(TCIFLUSH) and tcdrain() on the descriptor (libserial's FlushInputBuffer() and
  // DrainWriteBuffer() are these calls, less the retry on EINTR).
  SerialStatus flush_input_impl() final;
  SerialStatus drain_output_impl() final;

 private:
  tty::SystemPaths sys_;
  int fd_ = -1;
  std::uint32_t baud_ = 0;
};

}  // namespace snake3::hal
