#include "run/loop_scheduler.hpp"

#include <algorithm>

namespace snake3::app {

LoopScheduler::LoopScheduler(hal::Clock& clock, hal::Nanos period, int missed_deadline_budget,
                             hal::Nanos max_stall)
    : clock_(clock), period_(period), budget_(missed_deadline_budget), max_stall_(max_stall) {}

void LoopScheduler::start() {
  t0_ = clock_.now();
  next_index_ = 0;
  consecutive_misses_ = 0;
  total_misses_ = 0;
  ticks_ = 0;
  worst_late_ = worst_gap_ = worst_busy_ = total_busy_ = hal::Nanos{0};
}

TickTiming LoopScheduler::wait_next() {
  hal::Nanos scheduled = t0_ + next_index_ * period_;
  clock_.sleep_until(scheduled);
  const hal::Nanos now = clock_.now();
  current_.gap = now - scheduled;
  current_.stalled = current_.gap > max_stall_;
  current_.skipped = 0;
  worst_gap_ = std::max(worst_gap_, current_.gap);
  // Slots that ended entirely before `now` were skipped: each one is a miss.
  if (now - scheduled >= period_) {
    const std::int64_t skipped = (now - scheduled) / period_;
    current_.skipped = skipped;
    next_index_ += skipped;
    total_misses_ += skipped;
    consecutive_misses_ += static_cast<int>(std::min<std::int64_t>(skipped, 1'000'000));
    scheduled = t0_ + next_index_ * period_;
  }
  current_.index = next_index_;
  current_.scheduled = scheduled;
  current_.started = now;
  current_.late = now - scheduled;
  worst_late_ = std::max(worst_late_, current_.late);
  ++next_index_;
  ++ticks_;
  return current_;
}

hal::Nanos LoopScheduler::end_tick() {
  const hal::Nanos now = clock_.now();
  const hal::Nanos busy = now - current_.started;
  worst_busy_ = std::max(worst_busy_, busy);
  total_busy_ += busy;
  // The deadline of this tick is the start of the next slot.
  if (now > current_.scheduled + period_) {
    ++consecutive_misses_;
    ++total_misses_;
  } else if (current_.skipped == 0) {
    // On time, and started in its own slot. A tick that had to skip slots to get here keeps
    // the run of misses it found: ending on time after a gap does not undo the gap.
    consecutive_misses_ = 0;
  }
  return busy;
}

}  // namespace snake3::app
