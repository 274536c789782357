// LinuxClock: monotonic, and sleep_until sleeps to an absolute time.
#include <gtest/gtest.h>

#include "snake3/hal/linux_clock.hpp"

namespace snake3::hal {
namespace {

using namespace std::chrono_literals;

TEST(LinuxClock, NeverGoesBackwards) {
  LinuxClock c;
  Nanos last = c.now();
  for (int i = 0; i < 10000; ++i) {
    const Nanos t = c.now();
    ASSERT_GE(t, last);
    last = t;
  }
}

TEST(LinuxClock, SleepUntilReachesTheAbsoluteTime) {
  LinuxClock c;
  const Nanos target = c.now() + 5ms;
  c.sleep_until(target);
  const Nanos after = c.now();
  EXPECT_GE(after, target);
  EXPECT_LT(after - target, 50ms);
}

TEST(LinuxClock, SleepUntilThePastReturnsAtOnce) {
  LinuxClock c;
  const Nanos t0 = c.now();
  c.sleep_until(t0 - 1s);
  c.sleep_until(Nanos{0});
  EXPECT_LT(c.now() - t0, 5ms);
}

TEST(WireTime, TenBitTimesAByte) {
  EXPECT_EQ(wire_time(48, 1'000'000), 480us);       // the 8-servo SYNC_WRITE
  EXPECT_EQ(wire_time(1, 57'600), Nanos{173'612});  // 10 / 57600 s, rounded up
  EXPECT_EQ(wire_time(5, 0), Nanos{0});
}

}  // namespace
}  // namespace snake3::hal
