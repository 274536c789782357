#include "custom_baud.hpp"

// Only the kernel's own termios2 and ioctl numbers here (no <termios.h>: the two clash).
#include <asm/termbits.h>
#include <sys/ioctl.h>

#include <cerrno>

namespace snake3::hal::custom_baud {

bool set(int fd, std::uint32_t bps) {
  if (!in_range(bps)) {
    errno = EINVAL;
    return false;
  }
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return false;
  t.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  t.c_cflag |= BOTHER | (BOTHER << IBSHIFT);
  t.c_ispeed = bps;
  t.c_ospeed = bps;
  if (::ioctl(fd, TCSETS2, &t) != 0) return false;
  // A driver that cannot make the rate may quietly keep another (or report the rate its divisor
  // gives): what it holds must be within the 3 % a UART peer tolerates.
  const std::uint32_t got = get(fd);
  const std::uint32_t diff = got > bps ? got - bps : bps - got;
  if (got == 0 || diff > bps / 100 * 3) {
    errno = EINVAL;
    return false;
  }
  return true;
}

std::uint32_t get(int fd) {
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return 0;
  return t.c_ospeed;
}

}  // namespace snake3::hal::custom_baud
