#include "snake3/hal/termios_port.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace snake3::hal {

namespace {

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

}  // namespace

TermiosPort::~TermiosPort() {
  close();
}

SerialStatus TermiosPort::open_impl(std::string_view path, std::uint32_t baud) {
  const std::string p(path);
  auto fd = claim(p, baud, true);
  if (!fd) return fail(fd.error());
  const auto release = [&] {
    (void)::ioctl(*fd, TIOCNXCL);
    tty::close_retry(*fd);
  };
  if (::tcgetattr(*fd, &saved_) != 0) {
    set_open_error(p + ": cannot read its termios settings");
    release();
    return fail(SerialError::kOpenFailed);
  }
  const auto speed = constant_rate(baud);
  termios t = saved_;
  make_raw(t, speed.value_or(B38400));  // a custom rate replaces B38400 below
  if (::tcsetattr(*fd, TCSANOW, &t) != 0 || (!speed && !set_custom_rate(*fd, baud))) {
    set_open_error(p + ": the device refuses " + std::to_string(baud) + " bps");
    (void)::tcsetattr(*fd, TCSANOW, &saved_);
    release();
    return fail(SerialError::kBadBaud);
  }
  opened(p, *fd, baud);
  return {};
}

void TermiosPort::close_impl() {
  // Fails with EIO on a hung-up device; the descriptor (and its flock) is released regardless.
  (void)::tcsetattr(fd(), TCSANOW, &saved_);
  (void)::ioctl(fd(), TIOCNXCL);
  tty::close_retry(fd());
  closed();
}

SerialStatus TermiosPort::set_constant_rate(speed_t speed) {
  termios t{};
  if (::tcgetattr(fd(), &t) != 0) return fail(SerialError::kBadBaud);
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd(), TCSANOW, &t) != 0) return fail(SerialError::kBadBaud);
  return {};
}

}  // namespace snake3::hal
