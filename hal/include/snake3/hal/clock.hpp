#pragma once
// The monotonic clock: the seam through which time is injected.
// LinuxClock reads CLOCK_MONOTONIC; sim_bus's SimClock is stepped by the simulation so whole
// runs are deterministic and faster than real time.
#include <chrono>
#include <cstdint>

namespace snake3::hal {

// Nanoseconds on a monotonic time line. int64 ns wraps after 292 years; comparisons are plain.
using Nanos = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  // Current monotonic time.
  [[nodiscard]] virtual Nanos now() const = 0;
  // Blocks (or, for a simulated clock, advances time) until now() >= t. Returns at once when t
  // is already past. Never busy-waits.
  virtual void sleep_until(Nanos t) = 0;
};

// True once `now` has reached `deadline`.
[[nodiscard]] constexpr bool reached(Nanos now, Nanos deadline) {
  return now >= deadline;
}

// Wire time of `bytes` bytes at `baud` bits per second, 8N1 = 10 bit times a byte
// (docs/protocol.md, "Packets"). Rounded up to whole nanoseconds.
[[nodiscard]] constexpr Nanos wire_time(std::uint64_t bytes, std::uint32_t baud) {
  if (baud == 0) return Nanos{0};
  const std::uint64_t bits = bytes * 10U;
  return Nanos{static_cast<std::int64_t>((bits * 1'000'000'000ULL + baud - 1) / baud)};
}

}  // namespace snake3::hal
