#pragma once
// A hal::Clock for unit tests of the loop's bookkeeping: time moves only when the test (or
// sleep_until) moves it, so schedules and lateness are exact.
#include "snake3/hal/clock.hpp"

namespace snake3::app::testing {

class ManualClock final : public hal::Clock {
 public:
  [[nodiscard]] hal::Nanos now() const override { return now_; }
  void sleep_until(hal::Nanos t) override {
    ++sleeps_;
    if (t > now_) now_ = t;
  }
  void advance(hal::Nanos d) { now_ += d; }
  [[nodiscard]] int sleeps() const { return sleeps_; }

 private:
  hal::Nanos now_{1'000'000'000};  // not 0: the scheduler must not assume an origin
  int sleeps_ = 0;
};

}  // namespace snake3::app::testing
