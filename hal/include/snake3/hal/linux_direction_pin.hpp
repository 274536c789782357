#pragma once
// DirectionPin on a sysfs GPIO (/sys/class/gpio/gpioN/value).
//
// Why sysfs and not the GPIO character device (/dev/gpiochipN): the Mini2440 boards this
// firmware runs on ship 2.6.x to 4.x kernels; the character device appeared in 4.8 and its
// line-handle API only settled later, while sysfs GPIO exists on all of them. The value file
// is opened once and each set() is a single pwrite() of "1" or "0" (a few microseconds), so
// the pin can switch between a packet and its reply.
#include <string>

#include "snake3/hal/direction_pin.hpp"

namespace snake3::hal {

class SysfsDirectionPin final : public DirectionPin {
 public:
  // `gpio`: the kernel's GPIO number. `tx_level`: the level that drives the bus (most
  // 74HC126/74HC241 buffers: 1). `sysfs_root`: /sys/class/gpio, or a test directory.
  explicit SysfsDirectionPin(int gpio, bool tx_level = true,
                             std::string sysfs_root = "/sys/class/gpio");
  ~SysfsDirectionPin() override;
  SysfsDirectionPin(const SysfsDirectionPin&) = delete;
  SysfsDirectionPin& operator=(const SysfsDirectionPin&) = delete;

  // Exports the GPIO if needed, makes it an output, opens its value file, sets RX.
  PinStatus open();
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  PinStatus set(Direction d) override;
  [[nodiscard]] bool switches_direction() const override { return true; }

 private:
  int gpio_;
  bool tx_level_;
  std::string root_;
  int fd_ = -1;
};

}  // namespace snake3::hal
