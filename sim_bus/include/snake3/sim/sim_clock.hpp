#pragma once
// Simulated time (PX4-style lockstep): starts at 0 and moves only when someone
// sleeps on it (or a simulated port waits for bytes). Every advance calls the observer, which
// VirtualBus sets to step its chain, so motion, alarms and faults are functions of simulated time.
#include <functional>
#include <utility>

#include "snake3/hal/clock.hpp"

namespace snake3::sim {

class SimClock final : public hal::Clock {
 public:
  using Observer = std::function<void(hal::Nanos)>;

  [[nodiscard]] hal::Nanos now() const override { return now_; }
  // Advances to t (a past t returns at once) and steps the observer to it. Never blocks.
  void sleep_until(hal::Nanos t) override {
    if (t <= now_) return;
    now_ = t;
    if (observer_) observer_(t);
  }
  void advance(hal::Nanos dt) { sleep_until(now_ + dt); }
  void set_observer(Observer o) { observer_ = std::move(o); }

 private:
  hal::Nanos now_{0};
  Observer observer_;
};

}  // namespace snake3::sim
