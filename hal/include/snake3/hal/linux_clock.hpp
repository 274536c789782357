#pragma once
// The Linux monotonic clock: CLOCK_MONOTONIC (never CLOCK_REALTIME, which NTP and the user
// can step), absolute sleeps with clock_nanosleep(TIMER_ABSTIME) so a loop's period does not
// drift with the time spent in each tick.
#include "snake3/hal/clock.hpp"

namespace snake3::hal {

class LinuxClock final : public Clock {
 public:
  [[nodiscard]] Nanos now() const override;
  void sleep_until(Nanos t) override;
};

// CLOCK_MONOTONIC now: the one reader of the monotonic clock, for code that shares LinuxClock's
// time line (the TTY backends' read deadlines, dxl-sim's fault times).
[[nodiscard]] Nanos monotonic_now();

}  // namespace snake3::hal
