#include "snake3/hal/tty_port_base.hpp"

#include <array>
#include <cerrno>
#include <string>

#include "custom_baud.hpp"
#include "fd_io.hpp"

namespace snake3::hal {

namespace {

struct BaudEntry {
  std::uint32_t bps;
  speed_t speed;
};

// The termios B-constants of Linux (libserial's BaudRate values are exactly these).
constexpr std::array<BaudEntry, 29> kBauds{{
    {50, B50},           {75, B75},           {110, B110},         {134, B134},
    {150, B150},         {200, B200},         {300, B300},         {600, B600},
    {1200, B1200},       {1800, B1800},       {2400, B2400},       {4800, B4800},
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
    {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
    {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
    {3500000, B3500000},
}};

}  // namespace

std::optional<speed_t> TtyPortBase::constant_rate(std::uint32_t bps) {
  for (const auto& b : kBauds) {
    if (b.bps == bps) return b.speed;
  }
  return std::nullopt;
}

bool TtyPortBase::supported_baud(std::uint32_t baud) {
  return constant_rate(baud).has_value() || custom_baud::in_range(baud);
}

bool TtyPortBase::set_custom_rate(int fd, std::uint32_t bps) {
  return custom_baud::in_range(bps) && custom_baud::set(fd, bps);
}

Result<int, SerialError> TtyPortBase::claim(const std::string& path, std::uint32_t baud,
                                            bool set_exclusive) {
  if (!supported_baud(baud)) {
    set_open_error(path + ": " + std::to_string(baud) + " bps is not a rate a UART can be set to");
    return fail(SerialError::kBadBaud);
  }
  std::string why;
  auto fd = tty::open_exclusive(path, set_exclusive, sys_, why);
  if (!fd) set_open_error(std::move(why));
  return fd;
}

void TtyPortBase::opened(const std::string& path, int fd, std::uint32_t baud) {
  set_info(tty::describe(path, fd, sys_));
  fd_ = fd;
  baud_ = baud;
}

SerialStatus TtyPortBase::set_baud_impl(std::uint32_t baud) {
  const auto speed = constant_rate(baud);
  if (speed) {
    if (auto s = set_constant_rate(*speed); !s) return s;
  } else if (!set_custom_rate(fd_, baud)) {
    return fail(SerialError::kBadBaud);
  }
  baud_ = baud;
  return {};
}

SerialCount TtyPortBase::write_impl(std::span<const std::uint8_t> bytes) {
  bool gone = false;
  auto r = fdio::write_all(fd_, bytes, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialCount TtyPortBase::read_impl(std::span<std::uint8_t> buf, Nanos deadline) {
  bool gone = false;
  auto r = fdio::read_some(fd_, buf, deadline, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialStatus TtyPortBase::flush_input_impl() {
  if (::tcflush(fd_, TCIFLUSH) != 0) return fail(SerialError::kIo);
  return {};
}

SerialStatus TtyPortBase::drain_output_impl() {
  int r = 0;
  do {
    r = ::tcdrain(fd_);
  } while (r != 0 && errno == EINTR);
  if (r != 0) return fail(SerialError::kIo);
  return {};
}

}  // namespace snake3::hal
