#include "snake3/hal/termios_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <ctime>
#include <string>
#include <utility>

#include "custom_baud.hpp"
#include "fd_io.hpp"

namespace snake3::hal {

namespace {

struct BaudEntry {
  std::uint32_t bps;
  speed_t speed;
};

// The termios B-constants of Linux (libserial knows exactly these).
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

const BaudEntry* find_baud(std::uint32_t bps) {
  for (const auto& b : kBauds) {
    if (b.bps == bps) return &b;
  }
  return nullptr;
}

// Raw 8N1, no flow control, no echo, no signals, reads return what is there (VMIN = VTIME = 0).
void make_raw(termios& t, speed_t speed) {
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CREAD | CLOCAL;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
}

int close_retry(int fd) {
  int r = 0;
  do {
    r = ::close(fd);
  } while (r < 0 && errno == EINTR);
  return r;
}

}  // namespace

TermiosPort::~TermiosPort() {
  close();
}

bool TermiosPort::supported_baud(std::uint32_t baud) {
  return find_baud(baud) != nullptr || custom_baud::in_range(baud);
}

SerialStatus TermiosPort::open_impl(std::string_view path, std::uint32_t baud) {
  const BaudEntry* b = find_baud(baud);
  const std::string p(path);
  if (b == nullptr && !custom_baud::in_range(baud)) {
    set_open_error(p + ": " + std::to_string(baud) + " bps is not a rate a UART can be set to");
    return fail(SerialError::kBadBaud);
  }
  std::string why;
  auto fd = tty::open_exclusive(p, true, sys_, why);
  if (!fd) {
    set_open_error(std::move(why));
    return fail(fd.error());
  }
  if (::tcgetattr(*fd, &saved_) != 0) {
    set_open_error(p + ": cannot read its termios settings");
    (void)::ioctl(*fd, TIOCNXCL);
    close_retry(*fd);
    return fail(SerialError::kOpenFailed);
  }
  termios t = saved_;
  make_raw(t, b != nullptr ? b->speed : B38400);  // a custom rate replaces B38400 below
  if (::tcsetattr(*fd, TCSANOW, &t) != 0 || (b == nullptr && !custom_baud::set(*fd, baud))) {
    set_open_error(p + ": the device refuses " + std::to_string(baud) + " bps");
    (void)::tcsetattr(*fd, TCSANOW, &saved_);
    (void)::ioctl(*fd, TIOCNXCL);
    close_retry(*fd);
    return fail(SerialError::kBadBaud);
  }
  set_info(tty::describe(p, *fd, sys_));
  fd_ = *fd;
  baud_ = baud;
  return {};
}

void TermiosPort::close_impl() {
  // Fails with EIO on a hung-up device; the descriptor (and its flock) is released regardless.
  (void)::tcsetattr(fd_, TCSANOW, &saved_);
  (void)::ioctl(fd_, TIOCNXCL);
  close_retry(fd_);
  fd_ = -1;
}

SerialStatus TermiosPort::set_baud_impl(std::uint32_t baud) {
  const BaudEntry* b = find_baud(baud);
  if (b == nullptr) {
    if (!custom_baud::in_range(baud) || !custom_baud::set(fd_, baud)) {
      return fail(SerialError::kBadBaud);
    }
    baud_ = baud;
    return {};
  }
  termios t{};
  if (::tcgetattr(fd_, &t) != 0) return fail(SerialError::kBadBaud);
  ::cfsetispeed(&t, b->speed);
  ::cfsetospeed(&t, b->speed);
  if (::tcsetattr(fd_, TCSANOW, &t) != 0) return fail(SerialError::kBadBaud);
  baud_ = baud;
  return {};
}

SerialCount TermiosPort::write_impl(std::span<const std::uint8_t> bytes) {
  bool gone = false;
  auto r = fdio::write_all(fd_, bytes, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialCount TermiosPort::read_impl(std::span<std::uint8_t> buf, Nanos deadline) {
  bool gone = false;
  auto r = fdio::read_some(fd_, buf, deadline, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialStatus TermiosPort::flush_input_impl() {
  if (::tcflush(fd_, TCIFLUSH) != 0) return fail(SerialError::kIo);
  return {};
}

SerialStatus TermiosPort::drain_output_impl() {
  int r = 0;
  do {
    r = ::tcdrain(fd_);
  } while (r != 0 && errno == EINTR);
  if (r != 0) return fail(SerialError::kIo);
  return {};
}

}  // namespace snake3::hal
