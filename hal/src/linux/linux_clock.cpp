#include "snake3/hal/linux_clock.hpp"

#include <cerrno>
#include <ctime>

namespace snake3::hal {

Nanos monotonic_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return Nanos{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

Nanos LinuxClock::now() const {
  return monotonic_now();
}

void LinuxClock::sleep_until(Nanos t) {
  if (t.count() <= 0) return;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t.count() % 1'000'000'000);
  // Absolute: a signal (EINTR) just resumes the same wait.
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace snake3::hal
