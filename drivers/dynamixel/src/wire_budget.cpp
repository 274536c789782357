#include "snake3/dxl/wire_budget.hpp"

#include <algorithm>
#include <chrono>

namespace snake3::dxl {

hal::Nanos feedback_read_wire_time(std::uint32_t baud, std::uint32_t return_delay_us) {
  return hal::wire_time(8 + 12, baud) +
         std::chrono::microseconds(std::max(return_delay_us, kTurnaroundUs));
}

hal::Nanos torque_read_wire_time(std::uint32_t baud, std::uint32_t return_delay_us) {
  return hal::wire_time(8 + 7, baud) +
         std::chrono::microseconds(std::max(return_delay_us, kTurnaroundUs));
}

hal::Nanos tick_wire_time(int servos, int reads, std::uint32_t baud,
                          std::uint32_t return_delay_us) {
  // SYNC_WRITE of L = 4 bytes to N servos: LEN = 5N + 4, 5N + 8 bytes on the wire.
  const std::uint64_t sync_bytes = (5 * static_cast<std::uint64_t>(servos)) + 8;
  return hal::wire_time(sync_bytes, baud) + reads * feedback_read_wire_time(baud, return_delay_us);
}

}  // namespace snake3::dxl
