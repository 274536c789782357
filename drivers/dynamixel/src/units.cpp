#include "snake3/dxl/units.hpp"

#include <initializer_list>

namespace snake3::dxl {

BaudRegister bps_to_baud_register(std::uint32_t bps) {
  if (bps == 0) bps = 1;
  // bps = 2e6 / (v + 1): try the two integers around the exact solution, keep the nearer.
  const double exact = 2'000'000.0 / static_cast<double>(bps) - 1.0;
  const double lo = std::floor(exact);
  BaudRegister best{0, 0, 0.0};
  bool have = false;
  for (double cand : {lo, lo + 1.0}) {
    if (cand < 0.0 || cand > 254.0) continue;
    const auto v = static_cast<std::uint8_t>(cand);
    const std::uint32_t actual = baud_register_to_bps(v);
    const double err = (static_cast<double>(actual) - bps) / static_cast<double>(bps);
    if (!have || std::fabs(err) < std::fabs(best.error)) {
      best = {v, actual, err};
      have = true;
    }
  }
  if (!have) {  // beyond the register's reach: the nearest end
    const std::uint8_t v = exact < 0.0 ? 0 : 254;
    const std::uint32_t actual = baud_register_to_bps(v);
    best = {v, actual, (static_cast<double>(actual) - bps) / static_cast<double>(bps)};
  }
  return best;
}

std::optional<BaudRegister> ax12_baud(std::uint32_t bps) {
  if (bps == 0 || bps > kAxMaxBps) return std::nullopt;
  const BaudRegister r = bps_to_baud_register(bps);
  if (std::fabs(r.error) > kAxBaudTolerance) return std::nullopt;
  return r;
}

}  // namespace snake3::dxl
