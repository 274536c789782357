// The loop scheduler: absolute deadlines (no drift), lateness, the missed-deadline budget.
#include <gtest/gtest.h>

#include "manual_clock.hpp"
#include "run/loop_scheduler.hpp"

namespace snake3::app {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;
using testing::ManualClock;

TEST(LoopScheduler, SlotsStayOnTheGridWhateverEachTickTakes) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 10);
  s.start();
  const auto t0 = clock.now();
  // Ticks of varying length (all shorter than the period): slots must stay at t0 + k * 10 ms.
  const int work_us[] = {100, 9000, 2500, 0, 7300, 4000};
  for (int k = 0; k < 6; ++k) {
    const TickTiming t = s.wait_next();
    EXPECT_EQ(t.index, k);
    EXPECT_EQ(t.scheduled, t0 + k * milliseconds(10));
    EXPECT_EQ(t.late, hal::Nanos{0});
    clock.advance(microseconds(work_us[k]));
    EXPECT_EQ(s.end_tick(), microseconds(work_us[k]));
  }
  EXPECT_EQ(s.total_misses(), 0);
  EXPECT_EQ(s.worst_busy(), microseconds(9000));
}

TEST(LoopScheduler, WakeUpJitterIsLatenessButNotAMiss) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 10);
  s.start();
  (void)s.wait_next();
  clock.advance(microseconds(500));
  (void)s.end_tick();
  // Slot 1 at +10 ms; the OS wakes us 300 us late.
  struct LateClock : hal::Clock {
    ManualClock& c;
    explicit LateClock(ManualClock& m) : c(m) {}
    hal::Nanos now() const override { return c.now(); }
    void sleep_until(hal::Nanos t) override {
      c.sleep_until(t);
      c.advance(microseconds(300));
    }
  } late_clock(clock);
  LoopScheduler s2(late_clock, milliseconds(10), 10);
  s2.start();
  const auto a = s2.wait_next();
  EXPECT_EQ(a.late, microseconds(300));
  (void)s2.end_tick();
  EXPECT_EQ(s2.consecutive_misses(), 0);
  EXPECT_EQ(s2.worst_late(), microseconds(300));
}

TEST(LoopScheduler, OverrunsCountAsMissesAndSkippedSlotsAreNotReplayed) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 2);
  s.start();
  const auto t0 = clock.now();
  (void)s.wait_next();
  clock.advance(milliseconds(25));  // slot 0 runs into slot 2
  (void)s.end_tick();
  EXPECT_EQ(s.consecutive_misses(), 1);
  const TickTiming t = s.wait_next();
  // Slot 1 was skipped entirely (a second miss); slot 2 runs 5 ms late.
  EXPECT_EQ(t.index, 2);
  EXPECT_EQ(t.scheduled, t0 + milliseconds(20));
  EXPECT_EQ(t.late, milliseconds(5));
  EXPECT_EQ(s.consecutive_misses(), 2);
  EXPECT_FALSE(s.budget_exceeded());
  clock.advance(milliseconds(6));  // ends after slot 3 started: a third miss in a row
  (void)s.end_tick();
  EXPECT_TRUE(s.budget_exceeded());
  EXPECT_EQ(s.total_misses(), 3);
}

TEST(LoopScheduler, AnOnTimeTickResetsTheRun) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 5);
  s.start();
  (void)s.wait_next();
  clock.advance(milliseconds(11));
  (void)s.end_tick();
  EXPECT_EQ(s.consecutive_misses(), 1);
  (void)s.wait_next();
  clock.advance(milliseconds(1));
  (void)s.end_tick();
  EXPECT_EQ(s.consecutive_misses(), 0);
  EXPECT_EQ(s.total_misses(), 1);
}

// A 2 s stop of the process (SIGSTOP/SIGCONT, a swap storm) between two ticks: the tick after
// it is flagged stalled with the gap, its skipped slots count as misses, and ending that tick on
// time does not clear them (it used to: the budget never saw the stop).
TEST(LoopScheduler, AStopOfTheProcessIsAStallAndEndingTheNextTickOnTimeKeepsItsMisses) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 10, milliseconds(100));
  s.start();
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(s.wait_next().stalled);
    clock.advance(microseconds(500));
    (void)s.end_tick();
  }
  clock.advance(std::chrono::seconds(2));
  const TickTiming t = s.wait_next();
  EXPECT_TRUE(t.stalled);
  EXPECT_GE(t.gap, std::chrono::seconds(2) - milliseconds(10));
  EXPECT_EQ(t.skipped, 199);  // 1990.5 ms behind: 199 whole slots
  clock.advance(microseconds(500));
  (void)s.end_tick();
  EXPECT_EQ(s.consecutive_misses(), 199);
  EXPECT_TRUE(s.budget_exceeded());
  EXPECT_EQ(s.worst_gap(), t.gap);
  // The next tick on time in its own slot clears the run.
  EXPECT_FALSE(s.wait_next().stalled);
  clock.advance(microseconds(500));
  (void)s.end_tick();
  EXPECT_EQ(s.consecutive_misses(), 0);
}

TEST(LoopScheduler, LatenessUpToTheStallBoundIsNotAStall) {
  ManualClock clock;
  LoopScheduler s(clock, milliseconds(10), 10, milliseconds(100));
  s.start();
  (void)s.wait_next();
  clock.advance(milliseconds(100));  // the tick's own work ran 100 ms: the next starts 90 late
  (void)s.end_tick();
  const TickTiming t = s.wait_next();
  EXPECT_FALSE(t.stalled);
  EXPECT_EQ(t.gap, milliseconds(90));
  clock.advance(milliseconds(111));
  (void)s.end_tick();
  EXPECT_TRUE(s.wait_next().stalled);  // 101 ms after its slot
}

}  // namespace
}  // namespace snake3::app
