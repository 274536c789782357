#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <string>
#include <thread>

#include "snake3/hal/linux_direction_pin.hpp"

namespace snake3::hal {

namespace {

bool write_file(const std::string& path, std::string_view text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const ssize_t n = ::write(fd, text.data(), text.size());
  const bool ok = n == static_cast<ssize_t>(text.size()) || (n < 0 && errno == EBUSY);
  ::close(fd);
  return ok;
}

}  // namespace

SysfsDirectionPin::SysfsDirectionPin(int gpio, bool tx_level, std::string sysfs_root)
    : gpio_(gpio), tx_level_(tx_level), root_(std::move(sysfs_root)) {}

SysfsDirectionPin::~SysfsDirectionPin() {
  close();
}

PinStatus SysfsDirectionPin::open() {
  close();
  const std::string dir = root_ + "/gpio" + std::to_string(gpio_);
  if (::access(dir.c_str(), F_OK) != 0) {
    // EBUSY from export means "already exported": fine.
    if (!write_file(root_ + "/export", std::to_string(gpio_))) return fail(PinError::kOpenFailed);
  }
  // udev may need a moment to fix the permissions of a freshly exported pin: this runs once at
  // start-up, never in the loop, so a short bounded retry is acceptable.
  bool direction_ok = false;
  for (int attempt = 0; attempt < 20 && !direction_ok; ++attempt) {
    direction_ok = write_file(dir + "/direction", "out");
    if (!direction_ok) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!direction_ok) return fail(PinError::kOpenFailed);
  fd_ = ::open((dir + "/value").c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) return fail(PinError::kOpenFailed);
  return set(Direction::kRx);
}

void SysfsDirectionPin::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

PinStatus SysfsDirectionPin::set(Direction d) {
  if (fd_ < 0) return fail(PinError::kIo);
  const bool level = (d == Direction::kTx) == tx_level_;
  const char c = level ? '1' : '0';
  if (::pwrite(fd_, &c, 1, 0) != 1) return fail(PinError::kIo);
  return {};
}

}  // namespace snake3::hal
