#pragma once
// Fixed-rate scheduling of the gait loop on an injected hal::Clock.
//
// Tick k is scheduled at t0 + k * period on the monotonic line: absolute deadlines, so the rate
// never drifts however long a tick takes. A tick "misses its deadline" when its work ends after
// the next tick's scheduled start. A run of more than `missed_deadline_budget` consecutive
// misses is a fault. When a tick overruns by whole periods, the skipped
// slots are not replayed back to back (that would jerk the trajectory, which is sampled at the
// scheduled time): the schedule jumps to the slot now in progress and each skipped slot counts
// as a miss; a tick that skipped slots never clears the run of misses, even when its own work
// ends on time. A tick that starts more than `max_stall` after its slot (the process was
// stopped, the host swapped or stalled) is flagged `stalled`: the loop must not sample the
// trajectory at a time it jumped to (runtime_loop.cpp faults). Nothing here allocates or
// throws: it runs inside the tick.
#include <cstdint>

#include "snake3/hal/clock.hpp"

namespace snake3::app {

struct TickTiming {
  std::int64_t index = 0;   // slot number since start() (skipped slots count)
  hal::Nanos scheduled{0};  // the slot's start on the clock
  hal::Nanos started{0};    // when wait_next() returned
  hal::Nanos late{0};       // started - scheduled (>= 0)
  // How long after its own slot (the first not yet run) this tick started: the gap the loop
  // was away. Slots skipped because of it: `skipped`.
  hal::Nanos gap{0};
  std::int64_t skipped = 0;
  bool stalled = false;  // gap > max_stall
};

class LoopScheduler {
 public:
  LoopScheduler(hal::Clock& clock, hal::Nanos period, int missed_deadline_budget,
                hal::Nanos max_stall = hal::Nanos::max());

  // Starts the schedule: slot 0 is `now()`.
  void start();
  // Sleeps until the next slot (returns at once for slot 0) and reports its timing.
  TickTiming wait_next();
  // Marks the end of the current tick's work; returns the time the work took (ns).
  hal::Nanos end_tick();

  [[nodiscard]] hal::Nanos period() const { return period_; }
  [[nodiscard]] hal::Nanos max_stall() const { return max_stall_; }
  // The longest gap seen (see TickTiming::gap).
  [[nodiscard]] hal::Nanos worst_gap() const { return worst_gap_; }
  [[nodiscard]] hal::Nanos t0() const { return t0_; }
  // Consecutive ticks that missed their deadline, and whether that run exceeds the budget.
  [[nodiscard]] int consecutive_misses() const { return consecutive_misses_; }
  [[nodiscard]] bool budget_exceeded() const { return consecutive_misses_ > budget_; }
  [[nodiscard]] std::int64_t total_misses() const { return total_misses_; }
  [[nodiscard]] std::int64_t ticks() const { return ticks_; }
  [[nodiscard]] hal::Nanos worst_late() const { return worst_late_; }
  [[nodiscard]] hal::Nanos worst_busy() const { return worst_busy_; }
  [[nodiscard]] hal::Nanos total_busy() const { return total_busy_; }

 private:
  hal::Clock& clock_;
  hal::Nanos period_;
  int budget_;
  hal::Nanos max_stall_;
  hal::Nanos t0_{0};
  std::int64_t next_index_ = 0;
  TickTiming current_{};
  int consecutive_misses_ = 0;
  std::int64_t total_misses_ = 0;
  std::int64_t ticks_ = 0;
  hal::Nanos worst_late_{0};
  hal::Nanos worst_gap_{0};
  hal::Nanos worst_busy_{0};
  hal::Nanos total_busy_{0};
};

}  // namespace snake3::app
