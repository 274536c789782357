#pragma once
// Wire time of the gait loop's traffic: what one tick puts on the line, so the loop can tell
// whether full feedback fits its period.
#include <cstdint>

#include "snake3/hal/clock.hpp"

namespace snake3::dxl {

// A servo answers about 20 us after a request with return delay 0.
inline constexpr std::uint32_t kTurnaroundUs = 20;

// One READ(36, 6) of present position, speed and load: an 8-byte request, a 12-byte status
// and the servo's answer delay (its return delay, at least the turnaround).
[[nodiscard]] hal::Nanos feedback_read_wire_time(std::uint32_t baud, std::uint32_t return_delay_us);

// One READ(24, 1) of Torque Enable: an 8-byte request and a 7-byte status.
[[nodiscard]] hal::Nanos torque_read_wire_time(std::uint32_t baud, std::uint32_t return_delay_us);

// Nominal wire time of one tick at `baud`: one SYNC_WRITE of goal + speed (4 bytes) to
// `servos` servos plus `reads` feedback reads.
[[nodiscard]] hal::Nanos tick_wire_time(int servos, int reads, std::uint32_t baud,
                                        std::uint32_t return_delay_us);

}  // namespace snake3::dxl
